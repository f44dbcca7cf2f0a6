# %% [markdown]
# # 5 · The paper's claims, checked
#
# Each of the paper's ten headline claims is written as one or more conditions on seed means
# (`study.report.claims()`). For every condition we compute the paper's value (from its tables),
# ours, and a 95% bootstrap CI that resamples seeds with replacement (fixed RNG seed, so the page is
# deterministic). Its **margin** is positive exactly when the condition holds; a claim's margin is
# the smallest margin of its conditions. The verdict is computed, never typed:
#
# * **yes** — the 95% CI of the margin lies above 0;
# * **no** — it lies at or below 0;
# * **inconclusive** — it straddles 0, a job it needs is missing, or the sweep has fewer than
#   `MIN_SEEDS` seeds (no spread to resample).

# %% tags=["parameters"]
OUTPUTS = "../outputs"  # sweep folder; the environment variable DEMO_AUDIT_OUTPUTS overrides it

# %%
import pandas as pd
from IPython.display import Markdown, display

from study import report

OUTPUTS = report.resolve_outputs(OUTPUTS)
results = report.load_results(OUTPUTS)
display(Markdown(report.missing_note(results, OUTPUTS)))

# %% [markdown]
# ## Thresholds
# The words of the claims, made precise. These are the module constants the checks use.

# %%
pd.DataFrame(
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

# %% [markdown]
# ## The ten claims
# `paper` and `ours` are the claim's margin (> 0: holds); `detail` lists each condition's value.

# %%
claims = report.check_claims(results)
claims[["claim", "statement", "paper", "ours", "ci_low", "ci_high", "holds"]].set_index("claim").round(3)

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
# paper's, the rule, and the condition's own verdict.

# %%
parts = report.check_claim_parts(results)
parts.set_index(["claim", "condition"]).round(3)

# %% [markdown]
# ## Where ours and the paper disagree
# Conditions that hold in the paper's numbers but not (or not clearly) in ours, and the reverse.

# %%
diff = parts[parts["paper_holds"] != (parts["holds"] == "yes")]
if diff.empty:
    display(Markdown("Every condition that holds in the paper's tables also holds here, and vice versa."))
else:
    display(
        diff[["claim", "condition", "paper", "ours", "ci_low", "ci_high", "holds"]]
        .set_index("claim")
        .round(3)
    )
    display(Markdown(f"{len(diff)} condition(s) differ between the paper's tables and this sweep."))
