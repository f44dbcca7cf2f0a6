"""Does a metric detect a defect, or only its episode's length? Label-free and labelled diagnostics.

Where defective demos run longer (or shorter) than clean ones, any score that follows length
separates them without seeing the defect (arXiv 2606.10229 found it for five of seven metrics on
LIBERO). Three checks, each returning a value or, where it is undefined, None and the reason:

- `length_spearman`: Spearman's rank correlation of the scores with the episode lengths (no
  labels); `confound_severity` names its size by the bands of haptal-curate's
  `detect_length_confound` (|r| >= 0.3 mild, 0.5 moderate, 0.7 severe), except that equal lengths
  give no correlation (None), never "severe".
- `length_matched_auroc`: the AUROC within strata of similar length (cut at the quintiles),
  averaged over the strata that hold both classes, weighted by their clean x defective pairs. A
  metric that only measures length falls to 0.5 there.
- `honest_ceiling`: where every metric sees only the first steps of each demo, a defect injected
  after them cannot be seen; if a share p of the defective demos changed inside the window, no
  metric can beat p + (1 - p) / 2 on average.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats
from sklearn import metrics

SEVERITY_BANDS = ((0.7, "severe"), (0.5, "moderate"), (0.3, "mild"))  # |Spearman r| at or above
SEVERITIES = ("none", "mild", "moderate", "severe")
LENGTH_STRATA = 5  # quintiles of episode length
MIN_MATCHED_PAIRS = 50  # fewer clean x defective pairs of similar length: no matched AUROC


@dataclass(frozen=True)
class Diagnostic:
    """A diagnostic's value, or None with the reason it is undefined on this pool."""

    value: float | None
    reason: str | None = None


def length_spearman(scores: np.ndarray, lengths: np.ndarray) -> Diagnostic:
    """Spearman's r of score with episode length (no labels read)."""
    scores, lengths = np.asarray(scores, dtype=np.float64), np.asarray(lengths, dtype=np.float64)
    if len(scores) < 3:
        return Diagnostic(None, f"{len(scores)} demos: a rank correlation needs at least 3")
    if np.ptp(lengths) == 0:
        return Diagnostic(None, f"every demo has the same length ({int(lengths[0])} steps)")
    if np.ptp(scores) == 0:
        return Diagnostic(None, "every demo has the same score")
    return Diagnostic(float(stats.spearmanr(scores, lengths).statistic))


def confound_severity(spearman: Diagnostic) -> str | None:
    """`none|mild|moderate|severe` from |r|; None where the correlation is undefined."""
    if spearman.value is None:
        return None
    size = abs(spearman.value)
    return next((name for bound, name in SEVERITY_BANDS if size >= bound), "none")


def length_strata(lengths: np.ndarray, n: int = LENGTH_STRATA) -> np.ndarray:
    """Each demo's length stratum: cut at the `n`-quantiles of length, a length at a cut starting
    the stratum above it. Equal lengths are never split, and a length most demos share (a fixed
    horizon) is a stratum of its own, apart from the shorter ones."""
    lengths = np.asarray(lengths, dtype=np.float64)
    cuts = np.unique(np.quantile(lengths, np.arange(1, n) / n))
    return np.searchsorted(cuts, lengths, side="right")


def length_matched_auroc(
    scores: np.ndarray, is_clean: np.ndarray, lengths: np.ndarray, min_pairs: int = MIN_MATCHED_PAIRS
) -> Diagnostic:
    """The AUROC (clean = positive) within length strata, weighted by each stratum's pairs."""
    scores, is_clean = np.asarray(scores, dtype=np.float64), np.asarray(is_clean, dtype=bool)
    strata = length_strata(lengths)
    values, weights = [], []
    for stratum in np.unique(strata):
        inside = strata == stratum
        n_clean = int(is_clean[inside].sum())
        pairs = n_clean * int(inside.sum() - n_clean)
        if pairs:
            values.append(metrics.roc_auc_score(is_clean[inside], scores[inside]))
            weights.append(pairs)
    if sum(weights) < min_pairs:
        return Diagnostic(
            None,
            f"{sum(weights)} clean x defective pairs share a length stratum (fewer than {min_pairs}): "
            "the classes' lengths barely overlap",
        )
    return Diagnostic(float(np.average(values, weights=weights)))


def honest_ceiling(changed_inside: np.ndarray) -> tuple[float, float]:
    """(p, p + (1 - p) / 2): the share of defective demos whose change lies inside the scored
    window, and the mean AUROC no metric can beat when the others look clean."""
    inside = np.asarray(changed_inside, dtype=bool)
    if inside.size == 0:
        raise ValueError("honest_ceiling needs at least one defective demo")
    p = float(inside.mean())
    return p, p + (1 - p) / 2
