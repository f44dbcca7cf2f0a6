"""AUROC of metric scores against clean/defective labels."""

from __future__ import annotations

import numpy as np
import pytest

from study.metrics.detection import auroc, per_defect_auroc, roc_curve


def pair_count_auroc(scores: np.ndarray, is_clean: np.ndarray) -> float:
    """Count (clean, defective) pairs by hand: 1 if the clean one scores higher, 0.5 on a tie."""
    wins = 0.0
    for c in scores[is_clean]:
        for d in scores[~is_clean]:
            wins += 1.0 if c > d else 0.5 if c == d else 0.0
    return wins / (is_clean.sum() * (~is_clean).sum())


def test_auroc_matches_hand_pair_count_with_ties() -> None:
    scores = np.array([0.9, 0.4, 0.4, 0.7, 0.1, 0.8])
    is_clean = np.array([True, True, False, False, False, True])
    # Clean {0.9, 0.4, 0.8} vs defective {0.4, 0.7, 0.1}: wins 3 + (0.5 + 0 + 1) + 3 = 7.5 of 9.
    assert auroc(scores, is_clean) == pytest.approx(7.5 / 9)
    assert auroc(scores, is_clean) == pytest.approx(pair_count_auroc(scores, is_clean))


def test_auroc_is_one_minus_itself_when_scores_are_negated() -> None:
    rng = np.random.default_rng(0)
    scores, is_clean = rng.normal(size=50), rng.random(50) < 0.6
    assert auroc(-scores, is_clean) == pytest.approx(1 - auroc(scores, is_clean))


def test_auroc_needs_both_classes() -> None:
    with pytest.raises(ValueError, match="both clean and defective"):
        auroc(np.array([1.0, 2.0]), np.array([True, True]))


def test_per_defect_auroc_compares_clean_with_each_injector_alone() -> None:
    scores = np.array([5.0, 4.0, 1.0, 2.0, 6.0, 4.5])
    defects = ["clean", "clean", "tremor", "tremor", "truncation", "truncation"]
    out = per_defect_auroc(scores, defects)
    assert set(out) == {"tremor", "truncation"}
    assert out["tremor"] == pytest.approx(1.0)
    # Clean {5, 4} vs truncation {6, 4.5}: only 5 > 4.5 wins, 1 of 4 pairs.
    assert out["truncation"] == pytest.approx(0.25)


def test_roc_curve_runs_from_origin_to_corner() -> None:
    fpr, tpr = roc_curve(np.array([0.1, 0.9, 0.5, 0.3]), np.array([False, True, True, False]))
    assert (fpr[0], tpr[0]) == (0.0, 0.0) and (fpr[-1], tpr[-1]) == (1.0, 1.0)
    assert np.trapezoid(tpr, fpr) == pytest.approx(1.0)
