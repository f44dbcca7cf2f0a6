"""The paper's ten claims C1..C10 as computed conditions on seed means, with bootstrap verdicts.

Every threshold is a module constant: changing one changes a verdict, never a sentence.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from study.metrics import PAPER_DETECTORS, family
from study.report import reference as ref
from study.report.bootstrap import BOOT_SEED, N_BOOT, Means, ci, gap_recovered, resampled_means
from study.report.results import seeds_of

ACTION_ONLY = family("action-only")
CHANCE_BAND = 0.10  # "near chance": |AUROC - 0.5| < 0.10


CLEAR_DETECTOR = 0.60  # "clear detector": AUROC > 0.60 (CI lower bound above it)


INVERTED = 0.5 - CHANCE_BAND  # "inverted": AUROC < 0.40, clearly below chance


MIN_EFFECT = 5.0  # "improves"/"clear gap": a success difference above 5 percentage points


AT_TOLERANCE = 2.0  # "at or below no curation": no more than 2 points above it


MOST_OF_GAP = 0.5  # "closes most of the gap": gap recovered > 0.5


COMPARABLE_AUROC = 0.15  # "comparable AUROC": |difference| < 0.15


DIFFERENT_SHARE = 0.25  # "very different share of the gap": |difference in recovered| > 0.25


EXACT_TOL = 0.01  # "AUROC is x": within 0.01 of x


MIN_SEEDS = 2  # with fewer seeds there is no spread to bootstrap: every verdict is inconclusive


@dataclass(frozen=True)
class Part:
    """One condition of a claim: `value(means)` compared to `threshold` by `op` ('>', '<' or '≈')."""

    label: str
    value: Callable[[Means], np.ndarray]
    op: str
    threshold: float
    tol: float = 0.0

    def margin(self, m: Means) -> np.ndarray:
        """Positive exactly when the condition holds, so a CI above 0 means 'holds'."""
        v = self.value(m)
        if self.op == ">":
            return v - self.threshold
        if self.op == "<":
            return self.threshold - v
        return self.tol - np.abs(v - self.threshold)

    @property
    def rule(self) -> str:
        if self.op == "≈":
            return f"within ±{self.tol:g} of {self.threshold:g}"
        return f"{self.op} {self.threshold:g}"


@dataclass(frozen=True)
class Claim:
    cid: str
    statement: str
    parts: tuple[Part, ...]


def _best(m: Means, quantity: str, regime: str, metrics: Sequence[str]) -> np.ndarray:
    """Element-wise max over metrics; NaN if any is missing, so a claim never passes on a partial set."""
    return np.max(np.vstack([m(quantity, regime, k) for k in metrics]), axis=0)


def _auroc(regime: str, metric: str) -> Callable[[Means], np.ndarray]:
    return lambda m: m("auroc", regime, metric)


def lift(regime: str, metric: str) -> Callable[[Means], np.ndarray]:
    """Success of a metric minus success with no curation, in points."""
    return lambda m: m("success", regime, metric) - m("success", regime, "none")


def _gap(regime: str) -> Callable[[Means], np.ndarray]:
    return lambda m: m("success", regime, "oracle") - m("success", regime, "none")


def inverted_on_structural() -> tuple[str, ...]:
    """Action-only metrics the paper's Table II puts below chance (the 'inverted' ones of claim C8)."""
    return tuple(
        k for k in ACTION_ONLY if (r := ref.reference("auroc", "structural", k)) is not None and r.mean < 0.5
    )


def claims() -> tuple[Claim, ...]:
    """The paper's ten claims as conditions on seed means; every threshold is a module constant."""
    s, st = "subtle", "structural"
    # The paper's claims are about its seven metrics; other registered ones are reported beside them.
    others = [k for k in PAPER_DETECTORS if k != "iforest"]
    rest = [k for k in PAPER_DETECTORS if k not in ("iforest", "knn")]
    inverted = inverted_on_structural()
    length_s, length_st = ref.reference("auroc", s, "length"), ref.reference("auroc", st, "length")
    return (
        Claim(
            "C1",
            "subtle: isolation forest has the best AUROC, kNN the second best",
            (
                Part(
                    "iforest − best other detector (AUROC, subtle)",
                    lambda m: m("auroc", s, "iforest") - _best(m, "auroc", s, others),
                    ">",
                    0.0,
                ),
                Part(
                    "kNN − best detector other than iforest, kNN (AUROC, subtle)",
                    lambda m: m("auroc", s, "knn") - _best(m, "auroc", s, rest),
                    ">",
                    0.0,
                ),
            ),
        ),
        Claim(
            "C2",
            "structural: isolation forest near chance; kNN and alignment the only clear detectors",
            (
                Part("iforest AUROC (structural)", _auroc(st, "iforest"), "≈", 0.5, CHANCE_BAND),
                Part("kNN AUROC (structural)", _auroc(st, "knn"), ">", CLEAR_DETECTOR),
                Part("alignment AUROC (structural)", _auroc(st, "alignment"), ">", CLEAR_DETECTOR),
                Part(
                    "best action-only AUROC (structural)",
                    lambda m: _best(m, "auroc", st, ACTION_ONLY),
                    "<",
                    CLEAR_DETECTOR,
                ),
            ),
        ),
        Claim(
            "C3",
            "structural: smoothness and entropy score below chance",
            (
                Part("smoothness AUROC (structural)", _auroc(st, "smoothness"), "<", 0.5),
                Part("entropy AUROC (structural)", _auroc(st, "entropy"), "<", 0.5),
            ),
        ),
        Claim(
            "C4",
            "subtle: entropy is inverted and the ensemble inherits the inversion",
            (
                Part("entropy AUROC (subtle)", _auroc(s, "entropy"), "<", INVERTED),
                Part("ensemble AUROC (subtle)", _auroc(s, "ensemble"), "<", INVERTED),
            ),
        ),
        Claim(
            "C5",
            "subtle: a clear oracle-vs-contaminated gap that isolation forest mostly closes",
            (
                Part("oracle − none success gap, points (subtle)", _gap(s), ">", MIN_EFFECT),
                Part(
                    "iforest share of the gap recovered (subtle)",
                    lambda m: gap_recovered(m, s, "iforest"),
                    ">",
                    MOST_OF_GAP,
                ),
            ),
        ),
        Claim(
            "C6",
            "structural: the oracle-vs-contaminated gap is larger than on subtle",
            (Part("gap structural − gap subtle, points", lambda m: _gap(st)(m) - _gap(s)(m), ">", 0.0),),
        ),
        Claim(
            "C7",
            "structural: kNN recovers part of the gap; no action-only metric improves on no curation",
            (
                Part("kNN − none success, points (structural)", lift(st, "knn"), ">", MIN_EFFECT),
                Part(
                    "oracle − kNN success, points (structural)",
                    lambda m: m("success", st, "oracle") - m("success", st, "knn"),
                    ">",
                    0.0,
                ),
                Part(
                    "best action-only − none success, points (structural)",
                    lambda m: _best(m, "success", st, ACTION_ONLY) - m("success", st, "none"),
                    "<",
                    MIN_EFFECT,
                ),
            ),
        ),
        Claim(
            "C8",
            f"structural: the inverted action-only metrics ({', '.join(inverted)}) sit at or "
            "below no curation",
            (
                Part(
                    "best inverted − none success, points (structural)",
                    lambda m: _best(m, "success", st, inverted) - m("success", st, "none"),
                    "<",
                    AT_TOLERANCE,
                ),
            ),
        ),
        Claim(
            "C9",
            "structural: kNN and alignment detect comparably but recover very different gap shares",
            (
                Part(
                    "|kNN − alignment| AUROC (structural)",
                    lambda m: np.abs(m("auroc", st, "knn") - m("auroc", st, "alignment")),
                    "<",
                    COMPARABLE_AUROC,
                ),
                Part(
                    "|kNN − alignment| share of the gap recovered (structural)",
                    lambda m: np.abs(gap_recovered(m, st, "knn") - gap_recovered(m, st, "alignment")),
                    ">",
                    DIFFERENT_SHARE,
                ),
            ),
        ),
        Claim(
            "C10",
            "length AUROC is the paper's value on subtle and on structural",
            (
                Part(
                    "length AUROC (subtle)",
                    _auroc(s, "length"),
                    "≈",
                    length_s.mean if length_s else np.nan,
                    EXACT_TOL,
                ),
                Part(
                    "length AUROC (structural)",
                    _auroc(st, "length"),
                    "≈",
                    length_st.mean if length_st else np.nan,
                    EXACT_TOL,
                ),
            ),
        ),
    )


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


def check_claim_parts(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Every condition of every claim: the paper's value, ours, its 95% CI, and its own verdict."""
    point, boot = resampled_means(results, n_boot, seed)
    paper, n_seeds = Means.paper(), len(seeds_of(results))
    rows = []
    for claim in claims():
        for part in claim.parts:
            value, margin = float(part.value(point)[0]), float(part.margin(point)[0])
            lo, hi = ci(part.value(boot))
            m_lo, m_hi = ci(part.margin(boot))
            rows.append(
                {
                    "claim": claim.cid,
                    "condition": part.label,
                    "rule": part.rule,
                    "paper": float(part.value(paper)[0]),
                    "ours": value,
                    "ci_low": lo,
                    "ci_high": hi,
                    "holds": verdict(margin, m_lo, m_hi, n_seeds),
                    "paper_holds": bool(part.margin(paper)[0] > 0),
                }
            )
    return pd.DataFrame(rows)


def check_claims(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """One row per claim C1..C10; the number is the claim's smallest condition margin (> 0: holds).

    A claim is a conjunction, so its margin is the minimum of its conditions' margins,
    recomputed in each bootstrap resample; `holds` is 'yes' if that CI is above 0, and
    'no' as soon as one condition clearly fails, even if another cannot be evaluated.
    """
    point, boot = resampled_means(results, n_boot, seed)
    paper, n_seeds = Means.paper(), len(seeds_of(results))
    rows = []
    for claim in claims():
        ours_parts = np.vstack([p.margin(point) for p in claim.parts])
        boot_parts = np.vstack([p.margin(boot) for p in claim.parts])
        ours = float(np.min(ours_parts))  # NaN if any condition cannot be evaluated
        lo, hi = ci(np.min(boot_parts, axis=0))  # resamples lacking a condition drop out
        part_verdicts = [
            verdict(float(m[0]), *ci(b), n_seeds) for m, b in zip(ours_parts, boot_parts, strict=True)
        ]
        holds = "no" if "no" in part_verdicts else verdict(ours, lo, hi, n_seeds)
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
                "ours": ours,
                "ci_low": lo,
                "ci_high": hi,
                "holds": holds,
                "n_seeds": n_seeds,
                "detail": detail,
            }
        )
    return pd.DataFrame(rows)


def claim_sentence(row: pd.Series) -> str:
    """A sentence built from a computed verdict, so the prose can never contradict the table."""
    tail = {
        "yes": "reproduces: the 95% CI of its margin lies above 0",
        "no": "does not reproduce: the 95% CI of its margin lies at or below 0",
        "inconclusive": "is inconclusive: the CI straddles 0, or there are too few seeds to tell",
    }[row["holds"]]
    return (
        f"**{row['claim']}** ({row['statement']}) {tail} (margin {_fmt(row['ours'])}, "
        f"CI [{_fmt(row['ci_low'])}, {_fmt(row['ci_high'])}], paper {_fmt(row['paper'])})."
    )


def verdict_note(results: pd.DataFrame, ids: Sequence[str]) -> str:
    """Markdown: the computed verdict of the named claims, one sentence each."""
    checked = check_claims(results)
    rows = checked[checked["claim"].isin(ids)]
    return "\n".join(f"- {claim_sentence(row)}" for _, row in rows.iterrows())
