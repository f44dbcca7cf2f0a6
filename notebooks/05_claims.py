# %% [markdown]
# # The paper's claims, checked
#
# Each of the paper's ten headline claims is written as one or more conditions on seed means
# (`study.report.claims()`). For every condition we compute the paper's value (from its tables),
# ours, and a 95% bootstrap CI that resamples seeds with replacement (fixed RNG seed, so the page is
# deterministic). Its **margin** is positive exactly when the condition holds; a claim's margin is
# the smallest margin of its conditions, and a failing condition fails the claim even where another
# is undefined (a share of a gap that is not positive), so such resamples count as failures. The
# verdict is computed, never typed:
#
# * **yes** — the 95% CI of the margin lies above 0;
# * **no** — it lies at or below 0, or one condition's own margin CI does: a conjunction that
#   clearly fails one condition is "no", whatever the others (even one that cannot be evaluated);
# * **inconclusive** — it straddles 0, a job it needs is missing, or the sweep has fewer than
#   `MIN_SEEDS` seeds (no spread to resample).
#
# Each sentence below names what decided its verdict: the failing condition and its CI, the
# condition that cannot be evaluated, or the smallest margin and its CI. The pages that test each
# claim, and the figures that show it, are linked from the claims map on the landing page
# ({numref}`tab-claims-map`).

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import pandas as pd
from IPython.display import Markdown, display

from study import report
from study.report import readings as rd
from study.report import robustness as rb

OUTPUTS, results = report.open_sweep(OUTPUTS)

# %% [markdown]
# ## Thresholds
# The words of the claims, made precise ({numref}`tab-thresholds`). These are the module constants
# the checks use.

# %%
thresholds = pd.DataFrame(
    [
        ("near chance", f"|AUROC − 0.5| < {report.CHANCE_BAND}"),
        ("clear detector", f"AUROC > {report.CLEAR_DETECTOR} (CI lower bound above it)"),
        ("below chance", "AUROC < 0.5"),
        ("inverted", f"AUROC < {report.INVERTED:g}"),
        ("clear gap / improves", f"success difference > {report.MIN_EFFECT:g} points"),
        ("does not improve", f"success difference < {report.MIN_EFFECT:g} points"),
        ("at or below no curation", f"success difference < {report.AT_TOLERANCE:g} points"),
        ("closes most of the gap", f"share recovered > {report.MOST_OF_GAP}"),
        ("comparable AUROC", f"|difference| < {report.COMPARABLE_AUROC}"),
        ("very different share", f"|difference in share recovered| > {report.DIFFERENT_SHARE}"),
        ("AUROC is x", f"within ±{report.EXACT_TOL} of x"),
        ("enough seeds", f"at least {report.MIN_SEEDS}"),
        (
            "bootstrap",
            f"{report.N_BOOT} resamples of the seeds, RNG seed {report.BOOT_SEED}, percentile 95% CI",
        ),
    ],
    columns=["phrase", "meaning here"],
).set_index("phrase")
report.table(thresholds, "tab-thresholds", "The words of the claims and what they mean in the checks")

# %% [markdown]
# ## The ten claims
# In {numref}`tab-claims`, `paper` and `ours` are the claim's margin (> 0: holds); each condition's
# value is in {numref}`tab-conditions`.

# %%
claims = report.check_claims(results)
report.table(
    claims[["claim", "statement", "paper", "ours", "ci_low", "ci_high", "holds"]].set_index("claim"),
    "tab-claims",
    "The paper's claims: the smallest condition margin in the paper's tables and ours, with its CI",
)

# %%
display(Markdown("\n".join(f"- {report.claim_sentence(row)}" for _, row in claims.iterrows())))
tally = claims["holds"].value_counts().reindex(["yes", "no", "inconclusive"], fill_value=0)
display(
    Markdown(
        f"Of {len(claims)} claims, **{tally['yes']}** reproduce, **{tally['no']}** do not, and "
        f"**{tally['inconclusive']}** are inconclusive on this sweep "
        f"({claims['n_seeds'].iloc[0]} seed(s))."
    )
)

# %% [markdown]
# ## Every condition
# The value each condition tests (AUROC, success points or share of gap), ours with its CI, the
# paper's, the rule, and the condition's own verdict ({numref}`tab-conditions`).

# %%
parts = report.check_claim_parts(results)
report.table(
    parts.set_index(["claim", "condition"]),
    "tab-conditions",
    "Every condition of every claim: the paper's value, ours with its CI, the rule and its verdict",
)

# %% [markdown]
# ## Where ours and the paper disagree
# Conditions that hold in the paper's numbers but not (or not clearly) in ours, and the reverse
# ({numref}`tab-disagreements`).

# %%
diff = parts[parts["paper_holds"] != (parts["holds"] == "yes")]
display(
    report.table(
        diff[["claim", "condition", "paper", "ours", "ci_low", "ci_high", "holds"]].set_index("claim"),
        "tab-disagreements",
        "Conditions on which the paper's tables and this sweep disagree",
    )
)
if diff.empty:
    display(Markdown("Every condition that holds in the paper's tables also holds here, and vice versa."))
else:
    display(Markdown(f"{len(diff)} condition(s) differ between the paper's tables and this sweep."))

# %% [markdown]
# ## Across instruments: the claims map
# The same ten claims judged on the paper grid of every instrument variant this sweep ran in full
# (`+experiment=robustness`, `make claims-map`; the options of `conf/instrument/`), each on its own
# seeds with the same bootstrap ({numref}`tab-claims-by-instrument`). A claim that holds under one
# instrument and fails under another depends on a choice the paper leaves open.

# %%
claims_map = rb.claims_map(report.load_results(OUTPUTS, variant=None), sources=rd.job_sources(OUTPUTS))
display(
    report.table(
        claims_map.rename_axis("claim"),
        "tab-claims-by-instrument",
        "The claims map: each claim's verdict under each instrument variant (its seeds in brackets)",
    )
)
display(Markdown(rb.claims_map_sentence(claims_map)))
