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
# # Severity: does each detection verdict survive a milder or harsher defect?
#
# Each detection AUROC in the paper is measured at one severity per defect. Here each injector
# alone contaminates 40% of the pool at five levels of its main parameter (`+experiment=severity`,
# `conf/severity/`): where along the carry the gripper opens, the AR(1) noise sigma, the tremor
# amplitude, how much of the episode truncation keeps, and how long the detour lasts. All seven
# metrics score every pool over many seeds. Detection needs no policy, so these jobs stop after
# scoring (`stage=detect`).
#
# A metric **holds up** over a sweep if the 95% bootstrap CI of its AUROC stays above
# `SOLID` at every level (`study.report.severity.severity_verdicts`); the page names where it
# does not.

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import seaborn as sns
from IPython.display import Markdown, display

from study import report
from study.report import severity as severity_study

sns.set_theme(style="whitegrid", context="notebook")
OUTPUTS = report.resolve_outputs(OUTPUTS)
jobs = severity_study.severity_results(report.load_results(OUTPUTS, variant=None))
severity = severity_study.severity_table(jobs)
display(Markdown(severity_study.severity_note(jobs)))
display(Markdown(f"`SOLID` = {severity_study.SOLID:g}."))

# %% [markdown]
# ## AUROC against severity
# One panel per injector; each line a metric, with its 95% bootstrap CI over seeds
# ({numref}`fig-severity`). The dashed line marks the default level, the one the paper's regimes use.

# %%
injectors = list(dict.fromkeys(severity["regime"]))
fig, panels = report.panel_grid(injectors, "no severity jobs in this sweep", panel_size=(13 / 3, 3.4))
for ax, regime in panels:
    part = severity[severity["regime"] == regime]
    levels = sorted(set(part["level"]), key=severity_study.level_order)
    x = {level: k for k, level in enumerate(levels)}
    for metric, cells in part.groupby("metric", sort=False):
        cells = cells.sort_values("level", key=lambda c: c.map(severity_study.level_order))
        xs = cells["level"].map(x)
        ax.errorbar(
            xs,
            cells["auroc"],
            yerr=[cells["auroc"] - cells["ci_low"], cells["ci_high"] - cells["auroc"]],
            marker="o",
            capsize=2,
            label=report.LABELS[metric],
        )
    key = str(part["parameter"].iloc[0])
    if severity_study.default_level(key) in x:
        ax.axvline(x[severity_study.default_level(key)], color="0.4", ls="--", lw=1)
    ax.axhline(0.5, color="0.6", lw=0.8)
    ax.set_xticks(range(len(levels)), levels, fontsize=8)
    ax.set(
        title=regime.replace("_", " "), xlabel=key.removeprefix("defects."), ylabel="AUROC", ylim=(0, 1.02)
    )
if injectors:
    panels[0][0].legend(fontsize=7, loc="lower left", ncol=2)
fig.tight_layout()
report.figure(fig, OUTPUTS, "severity_auroc")

# %% [markdown]
# :::{glue:figure} severity_auroc
# :name: fig-severity
#
# Detection AUROC of the seven metrics at five severities of each injector alone (40% of the pool);
# bars: 95% bootstrap CI over seeds; dashed: the default severity.
# :::

# %% [markdown]
# ## Which verdicts survive
# Computed from {numref}`tab-severity`; never typed.

# %%
sentences = severity_study.severity_verdicts(severity)
display(Markdown("\n".join(f"- {s}" for s in sentences) if sentences else "_No severity jobs to judge._"))

# %% [markdown]
# ## Every cell

# %%
report.table(
    severity.set_index(["regime", "level", "metric"]).drop(columns=["label"]),
    "tab-severity",
    "Detection AUROC (mean and 95% CI over seeds) per injector, severity level and metric",
)
