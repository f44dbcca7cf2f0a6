"""Verdicts on the claims of `claims.py` from a sweep, each with the sentence that explains it.

A claim is a conjunction. Its verdict and its explanation come out of one function
(`judge`), so the prose cannot say "inconclusive" while naming a condition that clearly
failed: a condition whose margin CI lies at or below 0 makes the claim "no", whatever
the other conditions say (even one that cannot be evaluated), and the sentence names it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from study.report.bootstrap import BOOT_SEED, N_BOOT, Means, ci, resampled_means
from study.report.claims import MIN_SEEDS, Claim, Part, claims
from study.report.results import seeds_of

VERBS = {"yes": "reproduces", "no": "does not reproduce", "inconclusive": "is inconclusive"}


def verdict(point: float, lo: float, hi: float, n_seeds: int) -> str:
    """'yes' if the margin's CI is above 0, 'no' if at or below 0, else (or too few seeds) 'inconclusive'."""
    if n_seeds < MIN_SEEDS or not (np.isfinite(point) and np.isfinite(lo) and np.isfinite(hi)):
        return "inconclusive"
    if lo > 0:
        return "yes"
    if hi <= 0:
        return "no"
    return "inconclusive"


def _fmt(x: float) -> str:
    return f"{x:.3g}" if np.isfinite(x) else "n/a"


def _ci_text(lo: float, hi: float) -> str:
    return f"95% CI [{_fmt(lo)}, {_fmt(hi)}]"


@dataclass(frozen=True)
class PartCheck:
    """One condition evaluated on a sweep: its value, its margin (> 0: holds), the margin's CI, verdict."""

    part: Part
    value: float
    margin: float
    lo: float
    hi: float
    holds: str

    @property
    def name(self) -> str:
        return f"“{self.part.label} {self.part.rule}”"


@dataclass(frozen=True)
class Judgement:
    """A claim's verdict, the condition that decided it (if one did) and why, in words."""

    holds: str
    margin: float  # the conjunction's margin (`conjunction_margin`); NaN if it cannot be evaluated
    lo: float
    hi: float
    decided_by: str
    reason: str


def check_parts(claim: Claim, point: Means, boot: Means, n_seeds: int) -> list[PartCheck]:
    out = []
    for part in claim.parts:
        margin = float(part.margin(point)[0])
        lo, hi = ci(part.margin(boot))
        out.append(
            PartCheck(part, float(part.value(point)[0]), margin, lo, hi, verdict(margin, lo, hi, n_seeds))
        )
    return out


def conjunction_margin(margins: np.ndarray) -> np.ndarray:
    """Per column (a resample), the margin of "every condition holds" from the rows' margins.

    Three-valued, like a logical AND with unknowns: a condition that fails (margin <= 0)
    fails the conjunction even where another is undefined (NaN), so the smallest defined
    margin is the answer; otherwise an undefined condition leaves it undefined; otherwise it
    is the smallest margin. A share of a gap that is not positive is undefined exactly when
    the gap condition fails, so those resamples count as failures instead of dropping out.
    """
    defined = np.where(np.isnan(margins), np.inf, margins).min(axis=0)
    return np.where((defined <= 0) | ~np.isnan(margins).any(axis=0), defined, np.nan)


def judge(claim: Claim, point: Means, boot: Means, n_seeds: int) -> Judgement:
    """The verdict of a conjunction and the reason that decided it, from the same numbers.

    Order of the rules: too few seeds; a condition whose own CI is at or below 0 ('no',
    naming the one with the lowest upper bound); a conjunction that cannot be evaluated
    ('inconclusive', naming the undefined condition); else the CI of the conjunction's
    margin (`conjunction_margin`), recomputed in every resample.
    """
    checks = check_parts(claim, point, boot, n_seeds)
    smallest = float(conjunction_margin(np.array([[c.margin] for c in checks]))[0])
    lo, hi = ci(conjunction_margin(np.vstack([p.margin(boot) for p in claim.parts])))
    if n_seeds < MIN_SEEDS:
        why = f"{n_seeds} seed(s) leave no spread to resample; at least {MIN_SEEDS} are needed"
        return Judgement("inconclusive", smallest, lo, hi, "", why)
    failing = sorted((c for c in checks if c.holds == "no"), key=lambda c: c.hi)
    if failing:
        c = failing[0]
        why = (
            f"its condition {c.name} clearly fails: the value is {_fmt(c.value)}, and its margin "
            f"{_fmt(c.margin)} has a {_ci_text(c.lo, c.hi)} at or below 0"
        )
        return Judgement("no", smallest, lo, hi, c.part.label, why)
    if not np.isfinite(smallest):
        c = next(c for c in checks if not np.isfinite(c.margin))
        why = (
            f"its condition {c.name} cannot be evaluated on this sweep (a job it needs is missing, "
            "or its quantity is undefined, such as the share of a gap that is not positive)"
        )
        return Judgement("inconclusive", smallest, lo, hi, c.part.label, why)
    weakest = min((c for c in checks if np.isfinite(c.margin)), key=lambda c: c.margin)
    holds = verdict(smallest, lo, hi, n_seeds)
    spread = f"the conjunction's margin, {_fmt(smallest)}, has a {_ci_text(lo, hi)}"
    why = {
        "yes": f"{spread} above 0, so every condition holds",
        "no": f"{spread} at or below 0: some condition fails in nearly every resample (on the "
        f"seed means, the weakest is {weakest.name})",
        "inconclusive": f"{spread} that straddles 0 (the weakest condition is {weakest.name})",
    }[holds]
    return Judgement(holds, smallest, lo, hi, weakest.part.label, why)


def check_claim_parts(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Every condition of every claim: the paper's value, ours, its 95% CI, and its own verdict."""
    point, boot = resampled_means(results, n_boot, seed)
    paper, n_seeds = Means.paper(), len(seeds_of(results))
    rows = []
    for claim in claims():
        for c in check_parts(claim, point, boot, n_seeds):
            lo, hi = ci(c.part.value(boot))
            rows.append(
                {
                    "claim": claim.cid,
                    "condition": c.part.label,
                    "rule": c.part.rule,
                    "paper": float(c.part.value(paper)[0]),
                    "ours": c.value,
                    "ci_low": lo,
                    "ci_high": hi,
                    "holds": c.holds,
                    "paper_holds": bool(c.part.margin(paper)[0] > 0),
                }
            )
    return pd.DataFrame(rows)


def check_claims(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """One row per claim C1..C10; the number is the conjunction's margin (> 0: holds).

    `holds` and `reason` come from `judge`: 'no' as soon as one condition clearly fails,
    even if another cannot be evaluated; `decided_by` names the condition the reason cites.
    """
    point, boot = resampled_means(results, n_boot, seed)
    paper, n_seeds = Means.paper(), len(seeds_of(results))
    rows = []
    for claim in claims():
        j = judge(claim, point, boot, n_seeds)
        detail = "; ".join(
            f"{p.label}: {_fmt(float(p.value(point)[0]))} (paper {_fmt(float(p.value(paper)[0]))}), "
            f"needs {p.rule}"
            for p in claim.parts
        )
        rows.append(
            {
                "claim": claim.cid,
                "statement": claim.statement,
                "paper": float(np.min(np.vstack([p.margin(paper) for p in claim.parts]))),
                "ours": j.margin,
                "ci_low": j.lo,
                "ci_high": j.hi,
                "holds": j.holds,
                "decided_by": j.decided_by,
                "reason": j.reason,
                "n_seeds": n_seeds,
                "detail": detail,
                "evidence": claim.evidence,
            }
        )
    return pd.DataFrame(rows)


def claim_anchor(cid: str) -> str:
    """The book's label of a claim's verdict on the page that tests it (`claim-c5`)."""
    return f"claim-{cid.lower()}"


def evidence_refs(evidence: Sequence[str]) -> str:
    """MyST cross-references to the figures and tables that show a claim ('Figure 2.1, Table 2.3')."""
    return ", ".join(f"{{numref}}`{label}`" for label in evidence)


def claim_sentence(row: pd.Series) -> str:
    """A sentence built from a computed verdict and its reason, so the prose never contradicts it."""
    return (
        f"**{row['claim']}** ({row['statement']}) {VERBS[row['holds']]}: {row['reason']} "
        f"(paper's margin {_fmt(row['paper'])})."
    )


def verdict_note(results: pd.DataFrame, ids: Sequence[str], anchor: bool = True) -> str:
    """MyST: the verdict of the named claims, one paragraph each, with the figures that show them.

    With `anchor`, each paragraph carries the claim's label (`claim_anchor`), which the
    landing page's claims map links to; a claim should be anchored on one page only.
    """
    checked = check_claims(results)
    blocks = []
    for _, row in checked[checked["claim"].isin(ids)].iterrows():
        target = f"({claim_anchor(row['claim'])})=\n" if anchor else ""
        shown = f" Shown in {evidence_refs(row['evidence'])}." if len(row["evidence"]) else ""
        blocks.append(f"{target}{claim_sentence(row)}{shown}")
    return "\n\n".join(blocks)
