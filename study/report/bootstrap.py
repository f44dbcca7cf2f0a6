"""Bootstrap over seeds: every statistic recomputed from resampled seeds' means.

Seeds are resampled with replacement (a fixed RNG seed makes it deterministic),
so metrics that share a seed stay paired; a 95% CI is the percentile interval.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from study.report import reference as ref
from study.report.results import seeds_of, with_success

N_BOOT = 2000
BOOT_SEED = 0


class Means:
    """Per-(quantity, regime, metric) seed means for B resamples at once: `m(q, r, metric)` -> (B,)."""

    def __init__(self, values: np.ndarray, columns: dict[tuple[str, str, str], int]) -> None:
        self.values, self.columns = values, columns

    @property
    def size(self) -> int:
        return self.values.shape[0]

    def __call__(self, quantity: str, regime: str, metric: str) -> np.ndarray:
        j = self.columns.get((quantity, regime, metric))
        return np.full(self.size, np.nan) if j is None else self.values[:, j]

    @classmethod
    def paper(cls) -> Means:
        """The paper's table means as a single 'resample', so claims evaluate on it the same way."""
        cols, vals = {}, []
        for quantity, table in ref.TABLES.items():
            for regime, rows in table.items():
                for metric, value in rows.items():
                    if value is not None:
                        cols[(quantity, regime, metric)] = len(vals)
                        vals.append(value.mean)
        return cls(np.array([vals], dtype=float), cols)


def seed_matrix(results: pd.DataFrame) -> tuple[np.ndarray, dict[tuple[str, str, str], int]]:
    """(n_seeds, n_columns) matrix of auroc and success per (regime, metric); NaN where a job is missing."""
    results = with_success(results)
    seeds = seeds_of(results)
    cols: dict[tuple[str, str, str], int] = {}
    blocks: list[np.ndarray] = []
    if results.empty:
        return np.empty((0, 0)), cols
    for quantity in ("auroc", "success"):
        wide = results.pivot_table(
            index="seed", columns=["regime", "metric"], values=quantity, aggfunc="mean"
        )
        wide = wide.reindex(seeds)
        for key in wide.columns:
            cols[(quantity, *key)] = len(cols)
            blocks.append(wide[key].to_numpy(dtype=float))
    matrix = np.column_stack(blocks) if blocks else np.empty((len(seeds), 0))
    return matrix, cols


def resampled_means(
    results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED
) -> tuple[Means, Means]:
    """(point estimate over all seeds, n_boot bootstrap resamples of the seeds)."""
    matrix, cols = seed_matrix(results)
    n = matrix.shape[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: a metric missing in a resample
        point = np.nanmean(matrix, axis=0, keepdims=True) if n else np.full((1, len(cols)), np.nan)
        if n:
            idx = np.random.default_rng(seed).integers(0, n, size=(n_boot, n))
            boot = np.nanmean(matrix[idx], axis=1)
        else:
            boot = np.full((n_boot, len(cols)), np.nan)
    return Means(point, cols), Means(boot, cols)


def ci(samples: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Percentile interval of the finite resamples."""
    finite = samples[np.isfinite(samples)]
    if len(finite) == 0:
        return np.nan, np.nan
    alpha = (1 - level) / 2
    return float(np.quantile(finite, alpha)), float(np.quantile(finite, 1 - alpha))


def mean_ci(values: np.ndarray, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> tuple[float, float, float]:
    """Mean of one value per seed and its percentile CI over resampled seeds; NaN-free input."""
    if len(values) == 0:
        return np.nan, np.nan, np.nan
    idx = np.random.default_rng(seed).integers(0, len(values), size=(n_boot, len(values)))
    return float(values.mean()), *ci(values[idx].mean(axis=1))


def paired_change(
    wide: pd.DataFrame, level: float, n_boot: int = N_BOOT, seed: int = BOOT_SEED
) -> tuple[float, float, float]:
    """Mean and CI over seeds of column `level` minus the same seed's column 0 (the clean anchor) of a
    (seed x contamination) table; NaN where either column is missing."""
    if level not in wide or 0.0 not in wide:
        return np.nan, np.nan, np.nan
    return mean_ci((wide[level] - wide[0.0]).dropna().to_numpy(), n_boot, seed)


def gap_recovered(m: Means, regime: str, metric: str) -> np.ndarray:
    """(metric − none) / (oracle − none) in success; NaN where there is no positive gap to recover."""
    none, oracle = m("success", regime, "none"), m("success", regime, "oracle")
    gap = oracle - none
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(gap > 0, (m("success", regime, metric) - none) / gap, np.nan)
