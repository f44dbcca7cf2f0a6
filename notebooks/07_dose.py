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
# # Dose-response: how much of each defect does it take to hurt?
#
# The paper contaminates 40% of the pool and asks which metric removes the damage. This page asks
# the prior question: at what share does a defect start to hurt the policy at all? Each injector
# alone, and the subtle regime's mix, contaminates the pool at 0 to 60% (`+experiment=dose`,
# `make dose`); a policy is trained on N demos drawn from the uncurated pool (`none`) and from its
# clean demos only (`oracle`), over many training seeds, and judged on the large evaluation set.
# The structural regime is early release alone, so its curve is early release's. Which demos of a
# pool are clean, and what they hold, depends on the rate and the seed, not on the injector, so the
# oracle has one curve, run once per rate (`regime=any_defect`), drawn in every panel.
#
# * **change**: success at contamination c minus success on the all-clean pool (the anchor,
#   contamination 0, one pool shared by every curve), paired by seed, in points;
# * **hurts from c**: the lowest contamination whose paired change has its whole 95% bootstrap CI
#   below 0 (`study.report.dose.onset_of_harm`).

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import pandas as pd
import seaborn as sns
from IPython.display import Markdown, display

from study import report
from study.report import dose as dose_study

sns.set_theme(style="whitegrid", context="notebook")
OUTPUTS = report.resolve_outputs(OUTPUTS)
jobs = dose_study.dose_results(report.load_results(OUTPUTS, variant=None))
dose = dose_study.dose_table(jobs)
missing = dose_study.dose_missing(jobs)
display(Markdown(dose_study.dose_note(jobs, missing)))

# %% [markdown]
# ## Success against contamination
# Mean success over training seeds on the large evaluation set, with its 95% bootstrap CI
# ({numref}`fig-dose`).

# %%
regimes = [r for r in dict.fromkeys(dose["regime"]) if r != dose_study.ORACLE_POOL]
oracle = dose[dose["regime"] == dose_study.ORACLE_POOL]  # the regime-free curve, beside every injector's
fig, panels = report.panel_grid(regimes, "no dose jobs in this sweep", panel_size=(4, 3.3))
for ax, regime in panels:
    for metric, part in pd.concat([dose[dose["regime"] == regime], oracle]).groupby("metric"):
        label = report.LABELS[metric]
        ax.plot(part["contamination"], part["success"], marker="o", label=label)
        ax.fill_between(part["contamination"], part["ci_low"], part["ci_high"], alpha=0.2)
    ax.set(title=regime.replace("_", " "), xlabel="contamination", ylabel="success (%)", ylim=(0, 100))
    ax.legend(fontsize=8, loc="lower left")
fig.tight_layout()
report.figure(fig, OUTPUTS, "dose_response")

# %% [markdown]
# :::{glue:figure} dose_response
# :name: fig-dose
#
# Success of the policy trained on the uncurated pool and on its clean demos only (one curve for
# every defect: the clean demos of a pool do not depend on it), against the share of the pool the
# defect contaminates; bands: 95% bootstrap CI over training seeds.
# :::

# %% [markdown]
# ## At what contamination each defect starts to hurt
# Computed from the paired changes below ({numref}`tab-dose-onset`); never typed.

# %%
onset = dose_study.onset_of_harm(dose)
report.table(onset.set_index("regime"), "tab-dose-onset", "The onset of harm without curation, per defect")

# %%
for sentence in dose_study.dose_sentences(dose):
    display(Markdown(f"- {sentence}"))

# %% [markdown]
# ## Every point
# ({numref}`tab-dose`): success and its CI, and the paired change against the clean anchor.

# %%
report.table(
    dose.set_index(["regime", "metric", "contamination"]).round(1),
    "tab-dose",
    "Dose-response: success (%) and the paired change vs contamination 0, per defect and condition",
)
