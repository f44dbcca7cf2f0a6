"""The paper's ten claims C1..C10 as computed conditions on seed means (verdicts: `verdicts.py`).

Every threshold is a module constant: changing one changes a verdict, never a sentence.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from study.metrics import PAPER_DETECTORS, family
from study.report import reference as ref
from study.report.bootstrap import Means, gap_recovered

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
    """A conjunction of conditions; `evidence` names the book's figures and tables that show it."""

    cid: str
    statement: str
    parts: tuple[Part, ...]
    evidence: tuple[str, ...] = ()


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
            evidence=("tab-auroc-subtle", "fig-auroc"),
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
            evidence=("tab-auroc-structural", "fig-auroc"),
        ),
        Claim(
            "C3",
            "structural: smoothness and entropy score below chance",
            (
                Part("smoothness AUROC (structural)", _auroc(st, "smoothness"), "<", 0.5),
                Part("entropy AUROC (structural)", _auroc(st, "entropy"), "<", 0.5),
            ),
            evidence=("tab-auroc-structural", "fig-auroc"),
        ),
        Claim(
            "C4",
            "subtle: entropy is inverted and the ensemble inherits the inversion",
            (
                Part("entropy AUROC (subtle)", _auroc(s, "entropy"), "<", INVERTED),
                Part("ensemble AUROC (subtle)", _auroc(s, "ensemble"), "<", INVERTED),
            ),
            evidence=("tab-auroc-subtle", "fig-auroc"),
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
            evidence=("tab-success-subtle", "tab-gap-subtle", "fig-subtle-success"),
        ),
        Claim(
            "C6",
            "structural: the oracle-vs-contaminated gap is larger than on subtle",
            (Part("gap structural − gap subtle, points", lambda m: _gap(st)(m) - _gap(s)(m), ">", 0.0),),
            evidence=("tab-success-structural", "tab-success-subtle", "fig-structural-success"),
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
            evidence=("tab-lift-structural", "fig-structural-success"),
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
            evidence=("tab-lift-structural", "fig-structural-success"),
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
            evidence=("fig-auroc-vs-success", "tab-gap-recovered"),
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
            evidence=("tab-auroc-subtle", "tab-auroc-structural"),
        ),
    )
