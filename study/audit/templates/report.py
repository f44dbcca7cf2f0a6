# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Audit report
#
# What the audit beside this page found: every number is read from its audit.json and scores.csv
# (higher scores look better; the best `keep_fraction` of episodes by each metric are kept).

# %%
import os
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
from IPython.display import Markdown, display

from study.audit import report_figures as rf
from study.report.results import OUTPUTS_ENV

pd.set_option("display.max_colwidth", None)  # the whole path and every feature name
outputs = rf.load_outputs(Path(os.environ[OUTPUTS_ENV]))
episodes = rf.read_episodes_of(outputs)
display(Markdown("## The dataset"))
display(rf.summary(outputs, episodes))

# %%
for metric in outputs.metrics:
    display(Markdown(f"## {metric}"))
    fig, ax = plt.subplots(figsize=(9, 3))
    rf.ranked(ax, outputs, metric)
    plt.show()
    if outputs.labelled:
        fig, ax = plt.subplots(figsize=(9, 2.5))
        auroc = rf.by_label(ax, outputs, metric)
        plt.show()
        display(Markdown(f"Detection: {auroc}, 95% bootstrap interval over the labelled episodes."))
    fig, ax = plt.subplots(figsize=(5, 4))
    rf.paths(ax, outputs, episodes, metric)
    plt.show()

# %%
display(Markdown("## Scores and episode length"))
display(
    Markdown(
        "A metric whose Spearman |r| with length is 0.7 or more ranks episodes much as their length does."
    )
)
display(rf.length_table(outputs))
if len(outputs.metrics) > 1:
    display(Markdown("## How the metrics agree"))
    fig, ax = plt.subplots(figsize=(6, 5))
    rf.correlations(ax, outputs)
    plt.show()

# %%
display(Markdown("## Applying the keep-list"))
display(Markdown(rf.commands(outputs, episodes)))
