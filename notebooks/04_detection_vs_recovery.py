# %% [markdown]
# # Detecting a defect is not the same as recovering from it
#
# A metric can rank defective demos low and still yield a weak policy: what matters downstream is
# which demos it removes and how many clean ones go with them. The paper's Figure 3 puts structural
# detection (AUROC) against structural success; here is ours ({numref}`fig-auroc-vs-success`), then
# the share of the oracle-vs-contaminated gap each metric recovers in each regime
# ({numref}`tab-gap-recovered`).

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns
from IPython.display import Markdown, display

from study import report

OUTPUTS, results = report.open_sweep(OUTPUTS)

# %% [markdown]
# ## Does it reproduce here?
# The paper's claim this page bears on, checked from this sweep (rules and thresholds:
# {doc}`05_claims`). The sentence is built from the computed verdict, never typed.

# %%
display(Markdown(report.verdict_note(results, ["C9"])))

# %% [markdown]
# ## Structural AUROC against success (the paper's Figure 3)

# %%
auroc = report.summary(results, "auroc").query("regime == 'structural'").set_index("metric")
success = report.summary(results, "success").query("regime == 'structural'").set_index("metric")
both = auroc.add_suffix("_auroc").join(success.add_suffix("_success"), how="inner")
detectors = report.reported_detectors(results)  # the paper's seven, then any other metric run
both = both.loc[[m for m in detectors if m in both.index]]
fig, ax = plt.subplots(figsize=(7, 5))
if both.empty:
    report.note_figure(ax, "no structural jobs with both AUROC and success")
else:
    palette = dict(zip(detectors, sns.color_palette("tab20"), strict=False))
    for i, (metric, row) in enumerate(both.sort_values("mean_auroc").iterrows()):
        ax.errorbar(
            row["mean_auroc"],
            row["mean_success"],
            xerr=row["sd_auroc"],
            yerr=row["sd_success"],
            fmt=report.FAMILY_MARKERS[report.family_of(metric)],
            color=palette[metric],
            capsize=3,
        )
        ax.annotate(
            report.LABELS[metric],
            (row["mean_auroc"], row["mean_success"]),
            textcoords="offset points",
            xytext=(6, 4 + 11 * (i % 3)),  # staggered: points at equal success do not overprint
            fontsize=9,
        )
        a, s = (report.ref.reference(q, "structural", metric) for q in ("auroc", "success"))
        if a is not None and s is not None:
            ax.scatter(a.mean, s.mean, marker="o", facecolors="none", edgecolors="0.5", s=40)
    for metric, color in (("oracle", "tab:green"), ("none", "0.5")):
        if metric in success.index:
            ax.axhline(success.loc[metric, "mean"], ls="--", color=color, lw=1.2, label=report.LABELS[metric])
    ax.axvline(0.5, ls=":", color="0.6", lw=1)
    ax.scatter([], [], marker="o", facecolors="none", edgecolors="0.5", label="paper")
    for name in dict.fromkeys(report.family_of(m) for m in both.index):  # marker shape = family
        ax.scatter([], [], marker=report.FAMILY_MARKERS[name], color="0.3", label=name)
    ax.set_xlabel("detection AUROC (structural)")
    ax.set_ylabel("success (%) (structural)")
    ax.legend(fontsize=9, loc="best")
fig.tight_layout()
report.figure(fig, OUTPUTS, "fig3_auroc_vs_success")

# %% [markdown]
# :::{glue:figure} fig3_auroc_vs_success
# :name: fig-auroc-vs-success
#
# Structural regime: detection AUROC against success, one point per metric at its seed means, with
# the seed sd on both axes. Hollow gray markers are the paper's values; dashed lines: our oracle
# (green) and no-curation (gray) success.
# :::

# %% [markdown]
# ## Gap recovered
# (metric − none) / (oracle − none) from seed means: 0 = no better than no curation, 1 = as good as
# the oracle, negative = worse than no curation. 95% CI from resampling seeds; the paper's share is
# computed the same way from its tables (a dash where it lacks a row).

# %%
gaps = report.gap_table(results)
view = gaps.assign(
    ours=gaps["recovered"].round(2),
    ci=gaps.apply(
        lambda r: f"[{r['ci_low']:.2f}, {r['ci_high']:.2f}]" if pd.notna(r["ci_low"]) else "—", axis=1
    ),
    paper=gaps["paper"].round(2),
)
wide = view.pivot(index=["family", "label"], columns="regime", values=["ours", "ci", "paper"])
wide = wide.reindex([(report.family_of(m), report.LABELS[m]) for m in detectors])
wide.index.names = ["family", "metric"]
report.table(
    wide,
    "tab-gap-recovered",
    "Share of the oracle-vs-none gap each metric recovers, per regime, ours (with a 95% CI) and the paper's",
    digits=2,
)

# %% [markdown]
# ## Does detection predict recovery?
# Rank correlation between structural AUROC and structural success over the metrics of this sweep.

# %%
if len(both) >= 3 and both["mean_auroc"].nunique() > 1 and both["mean_success"].nunique() > 1:
    rho = both["mean_auroc"].corr(both["mean_success"], method="spearman")
    display(
        Markdown(
            f"Spearman ρ over {len(both)} metrics: **{rho:.2f}**. A high ρ alone would not settle "
            "the question: claim C9 ({ref}`C9 <claim-c9>`) asks whether metrics with *similar* "
            "AUROC recover *different* shares."
        )
    )
else:
    display(Markdown("_Too few metrics (or constant values) to compute a rank correlation._"))


# %% [markdown]
# ## The target: good in both regimes, under both judges
# What the paper says no metric does (and the policy-aware ones are built to do): detection AUROC
# ≥ 0.95 in the subtle *and* the structural regime, and at least 2/3 of the oracle-vs-contaminated
# gap recovered downstream in both. Judged on seed means for every metric of this sweep; `margin`
# is the smallest of the four (value − threshold), its CI from resampling seeds, `verdict` as for
# the claims (yes: the CI lies above 0).

# %%
target = report.target_table(results)
display(Markdown(report.target_note(target, report.oracle_gaps(results))))
report.table(
    target.drop(columns="key").set_index(["family", "metric"]),
    "tab-target",
    "The target: AUROC >= 0.95 and >= 2/3 of the gap recovered in both regimes, per metric",
    digits=3,
)
