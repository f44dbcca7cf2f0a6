# %% [markdown]
# # Detection: does a metric tell defective demos from clean ones?
#
# For every metric, regime and seed the sweep stored the AUROC of the metric's quality score
# against the hidden clean/defective label (clean = positive; 0.5 = chance; below 0.5 = the metric
# ranks defective demos as *better*). The paper reports that no metric is good in both regimes.
# Here we recompute its Tables I and II ({numref}`tab-auroc-subtle`, {numref}`tab-auroc-structural`)
# and its Figure 1 ({numref}`fig-auroc`) from our own sweep, with the paper's numbers (from
# `study/report/reference.py`) beside ours. If the sweep also ran the policy-aware metrics
# (`+experiment=policy_aware`: BC loss, policy disagreement, DemInf, Demo-SCORE), they appear after
# the paper's seven, marked as a third family beside "action-only" and "state-aware".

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
display(Markdown(report.verdict_note(results, ["C1", "C2", "C3", "C4", "C10"])))

# %% [markdown]
# ## Subtle perturbations (the paper's Table I)
# Mean ± sd over seeds (population sd, as in the paper); rows in the paper's order.

# %%
table1 = report.comparison_table(results, "auroc", "subtle")
report.table(
    report.shown(table1), "tab-auroc-subtle", "Detection AUROC on the subtle regime, ours beside the paper's"
)

# %% [markdown]
# ## The structural defect (the paper's Table II)

# %%
table2 = report.comparison_table(results, "auroc", "structural")
report.table(
    report.shown(table2),
    "tab-auroc-structural",
    "Detection AUROC on the structural regime, ours beside the paper's",
)

# %% [markdown]
# ## AUROC by metric and regime (the paper's Figure 1)
# {numref}`fig-auroc` puts both regimes side by side.

# %%
keys = list(report.reported_detectors(results))  # the paper's seven, then any other metric run
detect = results[results["metric"].isin(keys)].dropna(subset=["auroc"]).copy()
detect["label"] = detect["metric"].map(report.LABELS)
order = [report.LABELS[m] for m in keys]
fig, ax = plt.subplots(figsize=(9 + 0.6 * (len(keys) - 7), 4))
if detect.empty:
    report.note_figure(ax, "no detection results in this sweep")
else:
    sns.barplot(
        data=detect,
        x="label",
        y="auroc",
        hue="regime",
        hue_order=list(report.REGIMES),
        order=order,
        errorbar="sd",
        ax=ax,
        alpha=0.85,
    )
    paper = [
        (report.LABELS[m], r, v.mean)
        for r in report.REGIMES
        for m in keys
        if (v := report.ref.reference("auroc", r, m)) is not None
    ]
    width = 0.8 / len(report.REGIMES)
    for name, regime, value in paper:
        x = order.index(name) - 0.4 + width * (report.REGIMES.index(regime) + 0.5)
        ax.scatter(
            x,
            value,
            marker="D",
            color="black",
            s=18,
            zorder=3,
            label="paper" if (name, regime) == paper[0][:2] else None,
        )
    ax.axhline(0.5, ls="--", color="0.4", lw=1)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("")
    ax.set_ylabel("AUROC (clean = positive)")
    ax.legend(loc="upper right", fontsize=9)
    report.mark_families(ax, keys)
    plt.setp(ax.get_xticklabels(), rotation=20, ha="right")
fig.tight_layout()
report.figure(fig, OUTPUTS, "fig1_auroc")

# %% [markdown]
# :::{glue:figure} fig1_auroc
# :name: fig-auroc
#
# Detection AUROC by metric and regime. Bars are our seed means with the seed sd as error bars;
# black diamonds mark the paper's values; the dashed line is chance.
# :::

# %% [markdown]
# ## Which metrics flip between regimes?
# {numref}`tab-auroc-flips` gives the sign of (AUROC − 0.5) in each regime, from our means; "flips"
# marks a metric that is on the useful side of chance in one regime and on the inverted side in the
# other.

# %%
wide = report.summary(results, "auroc").pivot(index="metric", columns="regime", values="mean")
wide = wide.reindex([m for m in keys if m in wide.index])
if not wide.empty and set(report.REGIMES) <= set(wide.columns):
    wide["flips"] = (wide["subtle"] - 0.5) * (wide["structural"] - 0.5) < 0
    wide["useful in both (> 0.6)"] = (wide[list(report.REGIMES)] > report.CLEAR_DETECTOR).all(axis=1)
    wide.insert(0, "family", [report.family_of(m) for m in wide.index])
    display(
        report.table(
            wide.rename(index=report.LABELS),
            "tab-auroc-flips",
            "Mean AUROC per regime, and whether a metric flips sides of chance between them",
        )
    )
    both = [report.LABELS[m] for m in wide.index[wide["useful in both (> 0.6)"]]]
    display(
        Markdown(
            "Metrics above the clear-detector line in both regimes: "
            + (", ".join(both) if both else "none")
            + " (the paper found none among its seven)."
        )
    )
else:
    display(Markdown("_Both regimes are needed to compare; one is missing from this sweep._"))

# %% [markdown]
# ## Per-defect AUROC, subtle regime
# Clean demos against each injector's demos alone ({numref}`tab-per-defect`): which perturbation
# each metric actually sees.

# %%
report.table(
    report.per_defect_table(results, "subtle"),
    "tab-per-defect",
    "Subtle regime: AUROC of clean demos against each injector's demos alone",
)

# %% [markdown]
# ## ROC curves from the per-demo scores
# {numref}`fig-roc` draws them from each job's `scores.csv`.

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
for ax, regime in zip(axes, report.REGIMES, strict=True):
    roc = report.roc_table(OUTPUTS, results, regime)
    if roc.empty:
        report.note_figure(ax, f"no scores.csv for {regime}")
        continue
    for (name, _), curve in roc.groupby(["metric", "seed"], sort=False):
        color = sns.color_palette("tab10")[order.index(name) % 10]
        ax.plot(curve["fpr"], curve["tpr"], color=color, lw=1, alpha=0.6)
    for name in roc["metric"].unique():
        ax.plot([], [], color=sns.color_palette("tab10")[order.index(name) % 10], label=name)
    ax.plot([0, 1], [0, 1], ls="--", color="0.5", lw=1)
    ax.set_title(regime)
    ax.set_xlabel("false-positive rate (defective kept)")
    ax.legend(fontsize=8, loc="lower right")
axes[0].set_ylabel("true-positive rate (clean kept)")
fig.tight_layout()
report.figure(fig, OUTPUTS, "roc_curves")

# %% [markdown]
# :::{glue:figure} roc_curves
# :name: fig-roc
#
# ROC curves of every detector, one thin line per seed, clean demos as the positive class; the
# diagonal is chance.
# :::


# %% [markdown]
# ## Reading the two action-only surprises
# Two mechanisms in this testbed, read off the definitions rather than tuned:
#
# * **Entropy** averages the spread of all seven action channels, the gripper command included.
#   An early release opens the gripper partway through the carry, so the defective demo holds the
#   block for a shorter part of the episode and its gripper channel spreads less. Entropy therefore
#   scores those demos as *worse*, which makes it a good structural detector here, by way of a
#   channel the paper's argument treats as invisible to action statistics. The gripper command is
#   an action: a structural error made with the gripper is not hidden from action-only metrics.
# * **Smoothness** (SPARC) is made for one reaching movement. The expert's speed profile is a
#   sequence of reaches with pauses; tremor and noise fill the pauses, which raises the spectrum's
#   low-frequency peak and shortens the adaptive cut-off, so SPARC calls the perturbed demos
#   *smoother*. Truncation removes sub-movements and scores as smoother too.
