# %% [markdown]
# # Subtle perturbations downstream
#
# Does curating away subtle perturbations give a better policy? For each metric we trained a
# behaviour-cloning policy on demos drawn from the share of the pool the metric keeps, and counted
# successful rollouts. The oracle (clean demos only) and no curation bracket the result.
# {numref}`tab-success-subtle` is the paper's Table III; note that the paper gives no kNN or
# alignment rows for it (shown as a dash), and that it reads this regime's downstream spread across
# seeds as large ({numref}`fig-subtle-success`).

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
# The paper's claim this page bears on, checked from this sweep (rules and thresholds:
# {doc}`05_claims`). The sentence is built from the computed verdict, never typed.

# %%
display(Markdown(report.verdict_note(results, ["C5"])))

# %% [markdown]
# ## Success on the subtle regime (the paper's Table III)

# %%
table3 = report.comparison_table(results, "success", "subtle", digits=1)
report.table(
    report.shown(table3), "tab-success-subtle", "Success (%) on the subtle regime, ours beside the paper's"
)

# %% [markdown]
# ## The gap and how much of it each metric recovers
# Gap = oracle − no curation (percentage points). Recovered share = (metric − none) / (oracle − none),
# computed from seed means, with a 95% bootstrap CI over seeds ({numref}`tab-gap-subtle`); undefined
# when there is no positive gap.

# %%
gaps = report.gap_table(results)
sub = gaps[gaps["regime"] == "subtle"].set_index("label")
gap_points = sub["gap_points"].iloc[0] if len(sub) else float("nan")
paper_gap = report.Means.paper()("success", "subtle", "oracle") - report.Means.paper()(
    "success", "subtle", "none"
)
display(Markdown(f"Our oracle − none gap: **{gap_points:.1f}** points (paper: {paper_gap[0]:.1f})."))
report.table(
    sub[["family", "recovered", "ci_low", "ci_high", "paper"]],
    "tab-gap-subtle",
    "Subtle regime: share of the oracle-vs-none gap each metric recovers, with a seed-bootstrap CI",
    digits=2,
)

# %% [markdown]
# ## Per-seed success
# {numref}`fig-subtle-success` shows every seed: the spread across seeds is the reason to read this
# regime's downstream numbers with caution.

# %%
data = results[results["regime"] == "subtle"].dropna(subset=["success"]).copy()
fig, ax = plt.subplots(figsize=(9, 3.8))
if data.empty:
    report.note_figure(ax, "no subtle-regime jobs in this sweep")
else:
    data["label"] = data["metric"].map(report.LABELS)
    keys = [m for m in report.reported_conditions(results) if m in set(data["metric"])]
    order = [report.LABELS[m] for m in keys]
    sns.stripplot(data=data, x="label", y="success", order=order, ax=ax, size=6, color="tab:blue")
    sns.pointplot(
        data=data,
        x="label",
        y="success",
        order=order,
        ax=ax,
        errorbar=None,
        linestyles="none",
        markers="_",
        color="black",
        markersize=20,
    )
    ax.set_xlabel("")
    ax.set_ylabel("success (%)")
    report.mark_families(ax, keys)
    plt.setp(ax.get_xticklabels(), rotation=20, ha="right")
fig.tight_layout()
report.figure(fig, OUTPUTS, "subtle_success")

# %% [markdown]
# :::{glue:figure} subtle_success
# :name: fig-subtle-success
#
# Success (%) on the subtle regime: one dot per seed, the black bar at the mean over seeds.
# :::
