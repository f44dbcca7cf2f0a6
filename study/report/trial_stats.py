"""Statistics of trials grouped by operator: rank AUROC and Spearman, their length-controlled forms,
the within-operator Spearman, a bootstrap that draws an operator's trials together, and the exact
operator-permutation p of an AUROC (`study.report.jigsaws` reads them on the JIGSAWS audits)."""

from __future__ import annotations

import itertools
from math import comb

import numpy as np
import pandas as pd

from study.metrics.confound import length_strata

MIN_MATCHED_PAIRS = 20  # fewer good x bad pairs inside length strata: no length-matched AUROC
MIN_SURGEON_TRIALS = 3  # a surgeon's trials ranked within: at least three


def ranks(values: np.ndarray) -> np.ndarray:
    """1-based ranks, ties averaged (scipy's rankdata, at a tenth of its cost on a few dozen values)."""
    _, inverse, counts = np.unique(values, return_inverse=True, return_counts=True)
    return (np.cumsum(counts) - (counts - 1) / 2)[inverse]


def auroc(scores: np.ndarray, good: np.ndarray) -> float:
    """Mann-Whitney AUROC of good above bad (ties half); NaN without both classes."""
    n_good = int(good.sum())
    if n_good == 0 or n_good == len(good):
        return float("nan")
    ranked = ranks(scores)
    return float((ranked[good].sum() - n_good * (n_good + 1) / 2) / (n_good * (len(good) - n_good)))


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's r (the Pearson r of the ranks, ties averaged; scipy's spearmanr without its overhead,
    which a thousand resamples of a dozen metrics would feel); NaN below 3 points or for a constant."""
    if len(a) < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    return float(np.corrcoef(ranks(a), ranks(b))[0, 1])


def partial_spearman(score: np.ndarray, grs: np.ndarray, frames: np.ndarray) -> float:
    """Spearman of score with GRS given length: the partial correlation of their ranks."""
    r_sg, r_sl, r_gl = spearman(score, grs), spearman(score, frames), spearman(grs, frames)
    denominator = np.sqrt((1 - r_sl**2) * (1 - r_gl**2))
    # a score (or GRS) that ranks as length does leaves nothing once length is given: undefined, not 0/0 noise
    return float((r_sg - r_sl * r_gl) / denominator) if denominator > 1e-6 else float("nan")


def matched_auroc(scores: np.ndarray, good: np.ndarray, frames: np.ndarray) -> float:
    """AUROC within quintile strata of length, weighted by each stratum's good x bad pairs (NaN if few)."""
    strata = length_strata(frames)
    values, weights = [], []
    for stratum in np.unique(strata):
        inside = strata == stratum
        pairs = int(good[inside].sum()) * int((~good[inside]).sum())
        if pairs:
            values.append(auroc(scores[inside], good[inside]))
            weights.append(pairs)
    return float(np.average(values, weights=weights)) if sum(weights) >= MIN_MATCHED_PAIRS else float("nan")


def within_surgeon(scores: np.ndarray, grs: np.ndarray, surgeons: np.ndarray) -> float:
    """Mean over surgeons with several trials of the Spearman of score with GRS among their own trials."""
    values = [
        spearman(scores[surgeons == s], grs[surgeons == s])
        for s in np.unique(surgeons)
        if (surgeons == s).sum() >= MIN_SURGEON_TRIALS
    ]
    values = [v for v in values if not np.isnan(v)]
    return float(np.mean(values)) if values else float("nan")


STATISTICS = ("auroc", "spearman_grs", "within_surgeon", "matched_auroc", "partial_spearman")


def statistics(t: pd.DataFrame, metric: str) -> dict[str, float]:
    """Every statistic of one metric on one sample of trials."""
    s, good, grs, frames = (t[c].to_numpy(dtype=float) for c in (metric, "good", "grs", "frames"))
    good = good.astype(bool)
    return {
        "auroc": auroc(s, good),
        "spearman_grs": spearman(s, grs),
        "within_surgeon": within_surgeon(s, grs, t["surgeon"].to_numpy()),
        "matched_auroc": matched_auroc(s, good, frames),
        "partial_spearman": partial_spearman(s, grs, frames),
    }


# ---------------------------------------------------------------- surgeons as the unit


def surgeon_resamples(trials: pd.DataFrame, n_boot: int, seed: int) -> list[np.ndarray]:
    """Row indices of `n_boot` bootstrap samples drawing surgeons with replacement, each with all its trials.
    A resample whose trials are all good or all bad is drawn again (an AUROC needs both)."""
    rng = np.random.default_rng(seed)
    rows = {s: np.flatnonzero(trials["surgeon"].to_numpy() == s) for s in sorted(set(trials["surgeon"]))}
    names, good, out = list(rows), trials["good"].to_numpy(), []
    while len(out) < n_boot:
        picked = np.concatenate([rows[names[k]] for k in rng.integers(0, len(names), len(names))])
        if 0 < good[picked].sum() < len(picked):
            out.append(picked)
    return out


def permutation_p(trials: pd.DataFrame, metric: str) -> tuple[float, float] | None:
    """(p, its floor) of the AUROC under every choice of which surgeons are good, for a label constant per
    surgeon; None where a surgeon's trials carry different labels (GRS classes)."""
    by_surgeon = trials.groupby("surgeon")["good"].agg(["min", "max"])
    if (by_surgeon["min"] != by_surgeon["max"]).any():
        return None
    names, k = list(by_surgeon.index), int(by_surgeon["max"].sum())
    scores, surgeons = trials[metric].to_numpy(dtype=float), trials["surgeon"].to_numpy()
    observed = auroc(scores, trials["good"].to_numpy())
    null = [auroc(scores, np.isin(surgeons, chosen)) for chosen in itertools.combinations(names, k)]
    return float(np.mean(np.array(null) >= observed - 1e-12)), 1 / comb(len(names), k)
