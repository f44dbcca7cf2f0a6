"""Ensemble: the rank-normalised mean of the per-demo signal metrics.

    score_i = (1 / |M|) sum_{m in M} (rank_m(i) - 1) / (n - 1)

with rank_m the average-tie rank (1 = lowest) of demo i under member m, so
each member counts equally whatever its units. Members are the metrics that
judge a demo's own motion (smoothness, entropy, length, iforest), not the
pool-geometry ones (knn, alignment) the ensemble is compared against.
Smoothness reads the end-effector position from the states; the others read
only actions. The ensemble inherits entropy's sign: more action spread ranks
higher, which pulls noisy and trembling demos up.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.stats import rankdata

from study.data.demos import DemoView
from study.metrics.base import Metric, require, require_int
from study.metrics.entropy import Entropy
from study.metrics.iforest import IForest
from study.metrics.length import Length
from study.metrics.smoothness import Smoothness

MEMBERS: dict[str, Callable[[float, int], Metric]] = {
    "smoothness": lambda rate_hz, seed: Smoothness(rate_hz=rate_hz),
    "entropy": lambda rate_hz, seed: Entropy(),
    "length": lambda rate_hz, seed: Length(),
    "iforest": lambda rate_hz, seed: IForest(seed=seed),
}


def rank_normalise(scores: np.ndarray) -> np.ndarray:
    """Average-tie ranks mapped to [0, 1]; a single demo (or all tied) sits at 0.5."""
    if len(scores) == 1:
        return np.full(1, 0.5)
    return (rankdata(scores) - 1.0) / (len(scores) - 1.0)


@dataclass
class Ensemble:
    """Mean of the members' rank-normalised scores; higher = better on average."""

    name: str = "ensemble"
    label: ClassVar[str] = "ensemble"
    family: ClassVar[str] = "action-only"
    members: Sequence[str] = ("smoothness", "entropy", "length", "iforest")
    rate_hz: float = 20.0
    seed: int = 0

    def __post_init__(self) -> None:
        self.members = tuple(str(m) for m in self.members)
        require(
            len(self.members) >= 1
            and set(self.members) <= set(MEMBERS)
            and len(set(self.members)) == len(self.members),
            "members",
            list(self.members),
            f"a non-empty list of distinct names from {sorted(MEMBERS)}",
        )
        require(self.rate_hz > 0, "rate_hz", self.rate_hz, "> 0")
        self.seed = require_int("seed", self.seed, 0)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        ranks = [rank_normalise(MEMBERS[m](self.rate_hz, self.seed).score(views)) for m in self.members]
        return np.mean(ranks, axis=0)
