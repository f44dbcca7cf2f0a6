"""Curation: keep the top-scoring fraction of the pool, then sample exactly N."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from study.checks import require
from study.data.demos import LabelTable


@dataclass
class CurationConfig:
    keep_fraction: float | None = None  # None: 1 - contamination, so oracle keeps exactly the clean demos

    def __post_init__(self) -> None:
        if self.keep_fraction is not None:
            require(0.0 < self.keep_fraction <= 1.0, "curation.keep_fraction", self.keep_fraction, "(0, 1]")


def resolve_keep_fraction(keep_fraction: float | None, contamination: float) -> float:
    """The configured fraction, or by default 1 - contamination."""
    fraction = 1.0 - contamination if keep_fraction is None else keep_fraction
    if not 0.0 < fraction <= 1.0:
        raise ValueError(
            f"curation.keep_fraction={fraction!r} is out of range: allowed (0, 1]"
            + (" (the default is 1 - regime.contamination)" if keep_fraction is None else "")
        )
    return fraction


def rank_demos(demo_ids: Sequence[str], scores: np.ndarray) -> pd.DataFrame:
    """Table of demo_id, score, rank (1 = best); ties broken by demo id, so the
    ranking never depends on the order demos arrive in."""
    table = pd.DataFrame({"demo_id": list(demo_ids), "score": np.asarray(scores, dtype=float)})
    table = table.sort_values(["score", "demo_id"], ascending=[False, True], kind="mergesort")
    table["rank"] = np.arange(1, len(table) + 1)
    return table.reset_index(drop=True)


def n_kept(keep_fraction: float, pool_size: int) -> int:
    """How many demos a keep fraction keeps: round(keep_fraction * n), at least one."""
    return max(1, int(round(keep_fraction * pool_size)))


def keep_top(ranked: pd.DataFrame, keep_fraction: float) -> pd.DataFrame:
    """Add a `kept` column: True for the best n_kept(keep_fraction, n) demos."""
    return ranked.assign(kept=ranked["rank"] <= n_kept(keep_fraction, len(ranked)))


def oracle_scores(demo_ids: Sequence[str], labels: LabelTable) -> np.ndarray:
    """The only curation that reads labels: 1 for clean demos, 0 for defective."""
    return labels.is_clean(list(demo_ids)).astype(float)


def sample_training(kept_ids: Sequence[str], n_train: int, rng: np.random.Generator) -> list[str]:
    """Exactly `n_train` distinct demos drawn from the kept pool only."""
    if n_train > len(kept_ids):
        raise ValueError(
            f"scale.n_train={n_train} is larger than the kept pool ({len(kept_ids)} demos); "
            "raise scale.pool_size or curation.keep_fraction, or lower scale.n_train"
        )
    pool = sorted(kept_ids)
    return [pool[i] for i in sorted(rng.choice(len(pool), size=n_train, replace=False))]
