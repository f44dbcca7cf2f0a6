# ---
# jupyter:
#   jupytext:
#     cell_metadata_filter: tags,-all
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
# ---

# %% [markdown]
# # Real operators: the metrics on JIGSAWS surgeons
#
# Every other chapter grades metrics on demos whose defects we injected. JIGSAWS (Gao et al. 2014;
# Ahmidi et al. 2017) records eight surgeons on a da Vinci robot in three tasks, with each trial's
# self-reported skill (expert, intermediate, novice) and an expert-rated Global Rating Score (GRS,
# 6-30). Each task is audited twice (`make jigsaws`, docs/jigsaws.md): good = the experts
# (`skill`), or good = the top GRS tertile (`grs`). State: the instruments' tips, rotations and
# grippers; action: the surgeon's master commands. A surgeon's trials share a skill, so every CI
# here is a bootstrap over surgeons, not trials; each metric stands beside the length-only baseline
# (shorter = better) and is also shown length-controlled.

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import os

import numpy as np
from IPython.display import Markdown, display

from study import report
from study.report import jigsaws as jg

OUTPUTS = report.resolve_outputs(OUTPUTS)
audits = jg.load_audits(OUTPUTS)
table = jg.load_summary(OUTPUTS) if audits else None
display(Markdown(jg.data_note(OUTPUTS, audits, os.environ.get("JIGSAWS_ROOT"))))

# %% [markdown]
# ## Each metric beside the length baseline
# AUROC (good above bad) per task, metric and label, with its 95% CI over surgeons; the dashed
# line is the length baseline's AUROC, the grey one chance.

# %%
labels = ["skill", "grs"] if audits else []
fig, panels = report.panel_grid(labels, "no JIGSAWS audits in this sweep", panel_size=(7.0, 3.4), columns=1)
for ax, label in panels:
    part = table[table["label"] == label]
    metrics = [m for m in dict.fromkeys(part["metric"]) if m != jg.LENGTH]
    for k, task in enumerate(dict.fromkeys(part["task"])):
        cells = part[part["task"] == task].set_index("metric")
        xs = np.arange(len(metrics)) + (k - 1) * 0.22
        rows = cells.reindex(metrics)
        err = [rows["auroc"] - rows["auroc_low"], rows["auroc_high"] - rows["auroc"]]
        shown = ax.errorbar(xs, rows["auroc"], yerr=err, fmt="o", capsize=2, label=task, ms=4)
        ax.axhline(cells.loc[jg.LENGTH, "auroc"], color=shown[0].get_color(), ls="--", lw=0.8)
    ax.axhline(0.5, color="0.6", lw=0.8)
    ax.set_xticks(range(len(metrics)), [report.LABELS.get(m, m) for m in metrics], rotation=40, ha="right")
    ax.set_title(f"label: {label}", loc="left")
    ax.set(ylabel="AUROC", ylim=(-0.02, 1.02))
    ax.legend(fontsize=7, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, frameon=False)
fig.tight_layout()
report.figure(fig, OUTPUTS, "jigsaws_auroc")

# %% [markdown]
# :::{glue:figure} jigsaws_auroc
# :name: fig-jigsaws-auroc
#
# JIGSAWS: each metric's AUROC per task (good = experts, or the top GRS tertile), 95% CI from a
# bootstrap over surgeons; dashed: the length baseline of the task in the same colour.
# :::

# %% [markdown]
# ## What carries over from the paper
# Computed from the tables below, never typed: whether the state-aware metrics (kNN, alignment)
# beat the action-only ones, whether any metric beats length, and whether any ranks better trials
# higher on all three tasks.

# %%
gaps = jg.family_gaps(audits) if audits else None
sentences = jg.conclusions(table, gaps) if audits else []
display(Markdown("\n\n".join(sentences) if sentences else "_No JIGSAWS audits to judge._"))

# %% [markdown]
# ## Every (task, label)
# Per metric: the AUROC and its difference from the length baseline (paired: the same surgeon
# resamples), the AUROC within length strata (empty where few good x bad pairs share a stratum),
# the Spearman of the score with the GRS and its partial Spearman given length, and the mean
# Spearman among a surgeon's own trials; each with its 95% CI over surgeons.

# %%
for (task, label), cell in table.groupby(["task", "label"], sort=False) if audits else []:
    first = cell.iloc[0]
    display(
        report.table(
            jg.shown(cell),
            f"tab-jigsaws-{task.lower()}-{label}",
            f"JIGSAWS {task}, label {label}: {first['n_trials']} labelled trials of {first['n_surgeons']} "
            f"surgeons, {first['n_good']} good",
            index=True,
        )
    )
