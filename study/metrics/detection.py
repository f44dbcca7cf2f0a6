"""How well a metric's scores separate clean demos from defective ones.

AUROC with clean as the positive class: the probability that a random clean
demo scores higher than a random defective one (ties count half), the
Mann-Whitney U statistic divided by n_clean n_defective. 0.5 = chance; below
0.5 = the metric prefers defective demos (an inverted signal, reported as is).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sklearn import metrics

from study.data.demos import CLEAN


def _checked(scores: np.ndarray, is_clean: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    scores, is_clean = np.asarray(scores, dtype=np.float64), np.asarray(is_clean, dtype=bool)
    if scores.ndim != 1 or scores.shape != is_clean.shape:
        raise ValueError(
            f"scores {scores.shape} and is_clean {is_clean.shape} must be 1-D of the same length"
        )
    if not np.isfinite(scores).all():
        raise ValueError("scores must be finite to compute an AUROC")
    n_clean = int(is_clean.sum())
    if n_clean == 0 or n_clean == len(is_clean):
        raise ValueError(
            f"AUROC needs both clean and defective demos, got {n_clean} clean of {len(is_clean)}"
        )
    return scores, is_clean


def auroc(scores: np.ndarray, is_clean: np.ndarray) -> float:
    """P(score of a clean demo > score of a defective one), ties counted half."""
    scores, is_clean = _checked(scores, is_clean)
    return float(metrics.roc_auc_score(is_clean, scores))


def per_defect_auroc(scores: np.ndarray, defects: Sequence[str]) -> dict[str, float]:
    """AUROC of the clean demos against each injector's demos alone, keyed by injector name."""
    scores, defects = np.asarray(scores, dtype=np.float64), np.asarray(defects, dtype=object)
    clean = defects == CLEAN
    out = {}
    for name in sorted(set(defects.tolist()) - {CLEAN}):
        pick = clean | (defects == name)
        out[name] = auroc(scores[pick], clean[pick])
    return out


def roc_curve(scores: np.ndarray, is_clean: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(fpr, tpr) of keeping demos scoring at least each threshold; clean = positive."""
    scores, is_clean = _checked(scores, is_clean)
    fpr, tpr, _ = metrics.roc_curve(is_clean, scores)
    return fpr, tpr
