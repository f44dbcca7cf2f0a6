"""Alignment: agreement of a demo's state trajectory with the pool's mean trajectory.

Each state trajectory is resampled to `n_points` normalised times u_j (so a
truncated demo is stretched, and its missing ending shows up as a mismatch),
each state dimension is z-scored over all demos and times, and

    m(u_j)  = (1 / n) sum_i z_i(u_j)                     the pool's aggregate behaviour
    score_i = -(1 / n_points) sum_j || z_i(u_j) - m(u_j) ||_2

Higher = closer to what most demos do. Like a consensus filter it assumes
the majority of the pool is good and multimodal pools hurt it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from study.data.demos import DemoView
from study.metrics import features
from study.metrics.base import require_int


@dataclass
class Alignment:
    """Minus the mean over normalised time of the distance to the pool's mean state trajectory."""

    name: str = "alignment"
    label: ClassVar[str] = "trajectory alignment"
    family: ClassVar[str] = "state-aware"
    n_points: int = 50

    def __post_init__(self) -> None:
        self.n_points = require_int("n_points", self.n_points, 2)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        path = features.state_paths(views, self.n_points)  # (n, n_points, d_s)
        flat = path.reshape(-1, path.shape[2])
        scale = flat.std(axis=0)
        # z-score, centre on the mean trajectory, square: in place, the array is large at 10^5 demos.
        path /= np.where(scale > 0, scale, 1.0)  # the pool-wide shift cancels against the mean trajectory
        path -= path.mean(axis=0)
        np.square(path, out=path)
        return -np.sqrt(path.sum(axis=2)).mean(axis=1)
