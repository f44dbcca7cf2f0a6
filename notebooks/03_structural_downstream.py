# %% [markdown]
# # The structural defect downstream
#
# An early release plants a specific wrong action (opening the gripper mid-carry) in the training
# data. The paper finds this regime opens the largest downstream gap and that only kNN recovers a
# meaningful part of it. Below: the paper's Table IV ({numref}`tab-success-structural`) and Figure 2
# ({numref}`fig-structural-success`), recomputed from this sweep, and each metric's difference to
# no curation ({numref}`tab-lift-structural`).

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import matplotlib.pyplot as plt
import seaborn as sns
from IPython.display import Markdown, display

from study import report

OUTPUTS, results = report.open_sweep(OUTPUTS)

# %% [markdown]
# ## Does it reproduce here?
# The paper's claims this page bears on, checked from this sweep (rules and thresholds:
# {doc}`05_claims`). The sentences are built from the computed verdicts, never typed.

# %%
display(Markdown(report.verdict_note(results, ["C6", "C7", "C8"])))

# %% [markdown]
# ## Success on the structural regime (the paper's Table IV)

# %%
table4 = report.comparison_table(results, "success", "structural", digits=1)
report.table(
    report.shown(table4),
    "tab-success-structural",
    "Success (%) on the structural regime, ours beside the paper's",
)

# %% [markdown]
# ## Success by metric (the paper's Figure 2)

# %%
detectors = report.reported_detectors(results)  # the paper's seven, then any other metric run
data = results[(results["regime"] == "structural") & results["metric"].isin(detectors)]
data = data.dropna(subset=["success"]).copy()
stats = report.summary(results, "success")
stats = stats[stats["regime"] == "structural"].set_index("metric")
fig, ax = plt.subplots(figsize=(9, 4))
if data.empty:
    report.note_figure(ax, "no structural curation jobs in this sweep")
else:
    data["label"] = data["metric"].map(report.LABELS)
    keys = [m for m in detectors if m in set(data["metric"])]
    order = [report.LABELS[m] for m in keys]
    sns.barplot(
        data=data, x="label", y="success", order=order, errorbar="sd", ax=ax, color="tab:blue", alpha=0.8
    )
    for metric, color in (("oracle", "tab:green"), ("none", "0.5")):
        if metric in stats.index:
            ax.axhline(stats.loc[metric, "mean"], ls="--", color=color, lw=1.5, label=report.LABELS[metric])
    for i, key in enumerate(keys):
        if (value := report.ref.reference("success", "structural", key)) is not None:
            ax.scatter(
                i, value.mean, marker="D", color="black", s=18, zorder=3, label="paper" if i == 0 else None
            )
    ax.set_xlabel("")
    ax.set_ylabel("success (%)")
    ax.legend(fontsize=9, loc="upper right")
    report.mark_families(ax, keys)
    plt.setp(ax.get_xticklabels(), rotation=20, ha="right")
fig.tight_layout()
report.figure(fig, OUTPUTS, "fig2_structural_success")

# %% [markdown]
# :::{glue:figure} fig2_structural_success
# :name: fig-structural-success
#
# Success (%) on the structural regime by metric. Bars: our mean over seeds with the seed sd; dashed
# lines: the oracle (green) and no-curation (gray) means of this sweep; black diamonds: the paper's
# values.
# :::

# %% [markdown]
# ## Difference to no curation, with a seed-bootstrap CI
# Positive = the curated policy beats training on the contaminated pool; seeds are paired.

# %%
report.table(
    report.lift_table(results, "structural"),
    "tab-lift-structural",
    "Structural regime: success of each metric minus no curation (points), with a seed-bootstrap CI",
    digits=1,
)
