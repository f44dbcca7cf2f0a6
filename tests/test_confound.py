"""The length diagnostics on pools whose lengths and labels are constructed."""

from __future__ import annotations

import numpy as np
import pytest

from study.metrics import confound


def _pairwise_auroc(scores: np.ndarray, is_clean: np.ndarray) -> tuple[float, int]:
    """Mann-Whitney by brute force: P(clean > defective) + half the ties, and the pair count."""
    clean, bad = scores[is_clean], scores[~is_clean]
    wins = sum(float(c > b) + 0.5 * float(c == b) for c in clean for b in bad)
    return wins / (len(clean) * len(bad)), len(clean) * len(bad)


def test_a_score_that_is_length_is_severe_and_its_matched_auroc_is_undefined() -> None:
    lengths = np.r_[np.full(20, 60), np.full(30, 100)]  # clean finish early, defective run to the horizon
    is_clean = np.r_[np.ones(20, bool), np.zeros(30, bool)]
    scores = -lengths.astype(float)  # "shorter is better": AUROC 1.0 from length alone
    r = confound.length_spearman(scores, lengths)
    assert r.value == pytest.approx(-1.0) and confound.confound_severity(r) == "severe"
    matched = confound.length_matched_auroc(scores, is_clean, lengths)
    assert matched.value is None and "fewer than 50" in matched.reason


def test_within_length_strata_a_length_only_score_is_at_chance() -> None:
    rng = np.random.default_rng(0)
    lengths = np.repeat(np.arange(40, 90, 10), 40)  # five lengths, 40 demos each: the quintiles
    is_clean = rng.random(len(lengths)) < 0.6
    scores = lengths + 0.0
    matched = confound.length_matched_auroc(scores, is_clean, lengths)
    assert matched.value == pytest.approx(0.5)  # every stratum's scores tie
    # a score that does see the defect keeps its AUROC within strata: the weighted mean, by brute force
    seeing = lengths + 5.0 * is_clean + rng.normal(0, 3, len(lengths))
    expected, weights = zip(
        *[_pairwise_auroc(seeing[lengths == t], is_clean[lengths == t]) for t in np.unique(lengths)],
        strict=True,
    )
    got = confound.length_matched_auroc(seeing, is_clean, lengths).value
    assert got == pytest.approx(np.average(expected, weights=weights)) and got > 0.8


def test_equal_lengths_give_no_correlation_and_one_stratum() -> None:
    lengths = np.full(60, 100)
    is_clean = np.r_[np.ones(36, bool), np.zeros(24, bool)]
    scores = np.linspace(0, 1, 60)
    r = confound.length_spearman(scores, lengths)
    assert r.value is None and "same length (100 steps)" in r.reason
    assert confound.confound_severity(r) is None  # never "severe" for an undefined correlation
    plain, _ = _pairwise_auroc(scores, is_clean)
    assert confound.length_matched_auroc(scores, is_clean, lengths).value == pytest.approx(plain)
    assert confound.length_spearman(np.ones(60), np.arange(60)).reason == "every demo has the same score"


@pytest.mark.parametrize(
    ("r", "severity"), [(0.0, "none"), (0.29, "none"), (-0.3, "mild"), (0.55, "moderate"), (-0.71, "severe")]
)
def test_severity_bands_follow_the_size_of_the_correlation(r: float, severity: str) -> None:
    assert confound.confound_severity(confound.Diagnostic(r)) == severity


def test_the_honest_ceiling_counts_changes_inside_the_window() -> None:
    assert confound.honest_ceiling(np.array([True, False, False, False])) == (0.25, 0.625)
    assert confound.honest_ceiling(np.ones(5, bool)) == (1.0, 1.0)
    with pytest.raises(ValueError, match="at least one defective demo"):
        confound.honest_ceiling(np.array([], bool))


def test_a_shared_horizon_is_a_stratum_apart_from_the_shorter_demos() -> None:
    lengths = np.r_[np.full(70, 100), np.linspace(30, 90, 30).round()]  # a horizon and some cut short
    strata = confound.length_strata(lengths)
    assert len(set(strata[:70])) == 1 and not set(strata[:70]) & set(strata[70:])
    is_clean = np.r_[np.arange(70) % 2 == 0, np.zeros(30, bool)]  # the short ones all defective
    matched = confound.length_matched_auroc(lengths + 0.0, is_clean, lengths)
    assert matched.value == pytest.approx(0.5)  # length separates nothing among equal lengths
