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
# # Episode length: does a metric detect the defect, or only how long its demo runs?
#
# The author's follow-up (arXiv 2606.10229) found on LIBERO that most metrics separate early
# releases almost perfectly only because a dropped block runs the episode to its horizon while a
# clean demo stops at success. Our demos all ran the horizon, so the confound could not appear. Here
# they are recorded as real data are, until just after success (`testbed.episode_end=success`), on
# both testbeds; each metric is scored on whole demos and on the first steps of the shortest
# successful one (`detection.length_control=truncate detection.truncate_t=auto`), and every job
# reports its Spearman with length and its AUROC within length strata. The claims C11-C13 are
# judged by rules written before the sweep ran (`docs/decisions.md`, episode length).

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import pandas as pd
from IPython.display import Markdown, display

from study import report
from study.report import length as ln

OUTPUTS = report.resolve_outputs(OUTPUTS)
results = report.load_results(OUTPUTS, variant=None)
jobs = ln.length_jobs(results)
trained = ln.followup_jobs(results)
table = ln.auroc_table(jobs) if not jobs.empty else None
display(Markdown(ln.length_note(jobs, trained)))

# %% [markdown]
# ## Whole demos against their first steps
# Each metric's AUROC (clean = positive) on early release, mean and 95% bootstrap CI over seeds,
# whole and truncated, per testbed ({numref}`fig-length-auroc`). A metric that only follows length
# sits near 0 or 1 on whole demos and falls to 0.5 once every demo is cut to the same window.

# %%
testbeds = sorted(set(jobs["testbed"])) if not jobs.empty else []
empty = "no length-study jobs in this sweep"
fig, panels = report.panel_grid(testbeds, empty, panel_size=(6.5, 3.4), columns=2)
for ax, testbed in panels:
    part = table.loc[testbed]
    metrics = list(dict.fromkeys(part.index.get_level_values("metric")))
    for offset, control in ((-0.15, "whole"), (0.15, "truncated")):
        if control not in part.index.get_level_values("control"):
            continue
        cells = part.loc[control].reindex(metrics)
        xs = [k + offset for k in range(len(metrics))]
        ax.errorbar(
            xs,
            cells["auroc"],
            yerr=[cells["auroc"] - cells["ci_low"], cells["ci_high"] - cells["auroc"]],
            fmt="o",
            capsize=2,
            label=control,
        )
    ax.axhline(0.5, color="0.6", lw=0.8)
    labels = [report.LABELS[m] for m in metrics]
    ax.set_xticks(range(len(metrics)), labels, rotation=45, ha="right", fontsize=8)
    ax.set(title=testbed, ylabel="AUROC", ylim=(-0.02, 1.02))
if testbeds:
    panels[0][0].legend(fontsize=8, loc="lower left")
fig.tight_layout()
report.figure(fig, OUTPUTS, "length_auroc")

# %% [markdown]
# :::{glue:figure} length_auroc
# :name: fig-length-auroc
#
# Detection AUROC on success-ended early-release pools: whole demos and the first steps of the
# shortest successful demo; bars: 95% bootstrap CI over seeds.
# :::

# %% [markdown]
# ## The claims
# Computed from {numref}`tab-length` and the follow-up protocol's jobs ({numref}`tab-followup`);
# never typed.

# %%
sentences = ln.verdict_lines(table, jobs, trained) if table is not None else []
display(Markdown("\n\n".join(sentences) if sentences else "_No length-study jobs to judge._"))

# %% [markdown]
# ## Every cell
# Beside each AUROC: its AUROC within length strata (empty where the classes' lengths do not
# overlap), its Spearman with episode length, the window a truncated metric saw and the honest
# ceiling that window allows.

# %%
report.table(
    table if table is not None else pd.DataFrame(),
    "tab-length",
    "Detection on success-ended demos per testbed, length control and metric (means over seeds)",
)

# %% [markdown]
# ## The follow-up's protocol beside its published numbers
# A pool of 80 (20 clean, 60 early releases), kNN, the isolation forest and alignment fitted on 50
# clean demos drawn apart (`reading=followup`, the one exception to our label wall), keep the top
# 60 and train on them; the published LIBERO values (3 seeds) beside ours. Its released scores were
# matched to labels by position while its demos loaded in lexicographic key order, so its
# published AUROCs are not what its scores give against their own demos' labels.

# %%
report.table(
    ln.followup_table(trained),
    "tab-followup",
    "The follow-up protocol per testbed and condition: AUROC and curated success (%) with 95% CIs, "
    "and the follow-up's published LIBERO values",
)

# %% [markdown]
# ## Matched by position: what the follow-up's label order does to our scores
# The follow-up's code saves its clean demos first (`demo_0`, `demo_1`, ...), reads them back in
# lexicographic key order (`demo_0, demo_1, demo_10, ...`) and matches the scores to labels by
# position. Its released scores reproduce its published AUROCs that way, and give others matched by
# key (`study.report.reference.FOLLOWUP_LABEL_ORDER`, below). Here each whole-demo job's own
# `scores.csv` is read both ways ({numref}`tab-label-order`): by id, as this study's label wall joins
# them, and by position after the same save-and-load order.

# %%
from study.report.reference import FOLLOWUP_LABEL_ORDER

released = [
    f"{m} {pos:.3f} by position (published), {key:.3f} by key"
    for m, (pos, key) in FOLLOWUP_LABEL_ORDER.items()
]
display(Markdown("The follow-up's released scores: " + "; ".join(released) + "."))
report.table(
    ln.misalignment_table(jobs, OUTPUTS) if not jobs.empty else pd.DataFrame(),
    "tab-label-order",
    "AUROC of each whole-demo job's scores matched to labels by id and by position after a "
    "lexicographic load (means over seeds)",
)

# %% [markdown]
# ## The follow-up repository's own sweep
# Its code sweeps the contamination rate and the keep fraction on the same 80-demo pool without
# reporting it (`make followup-sweep`, seeds 10..14): `none` and the best detector of the protocol's
# seeds (kNN, tied with gripper timing at AUROC 1.000 and first in the registry's order) train on the
# kept count, the oracle on the kept clean demos, at most the kept count ({numref}`tab-followup-sweep`).

# %%
report.table(
    ln.sweep_table(results),
    "tab-followup-sweep",
    "Curated success (%) with its 95% CI per contamination rate, keep fraction and condition, and the "
    "demos each trained on",
)
