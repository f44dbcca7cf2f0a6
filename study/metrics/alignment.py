"""Alignment: agreement of a demo's state trajectory with the pool's mean trajectory.

Each state trajectory is resampled to `n_points` normalised times u_j (so a
truncated demo is stretched, and its missing ending shows up as a mismatch),
each state dimension is z-scored over all demos and times, and

    m(u_j)  = (1 / n) sum_i z_i(u_j)                     the pool's aggregate behaviour
    score_i = -(1 / n_points) sum_j || z_i(u_j) - m(u_j) ||_2

Higher = closer to what most demos do. Like a consensus filter it assumes
the majority of the pool is good and multimodal pools hurt it.

The paper says only "agrees with the dataset's aggregate behavior"; `kind` picks
the reading: `trajectory` (default, above) or `mean_state_cosine`, the cosine of a
demo's time-averaged state with the pool's average of those (the seed paper's public
code, there against clean demos: here against the pool, which reads no label).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from study.data.demos import DemoView
from study.metrics import features
from study.metrics.base import require, require_int
from study.metrics.reference import ReferenceFit
from study.metrics.registry import register_metric

KINDS = ("trajectory", "mean_state_cosine")


@register_metric(order=7, paper=True)
@dataclass
class Alignment(ReferenceFit):
    """Minus the mean over normalised time of the distance to the pool's mean state trajectory."""

    name: str = "alignment"
    label: ClassVar[str] = "trajectory alignment"
    family: ClassVar[str] = "state-aware"
    n_points: int = 50
    kind: str = "trajectory"
    fit_on: str = "pool"  # pool: the pool's mean path; clean_set: the clean demos' (reference.py)

    def __post_init__(self) -> None:
        require(self.kind in KINDS, "kind", self.kind, " | ".join(KINDS))
        self.check_fit_on()
        self.n_points = require_int("n_points", self.n_points, 2)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        if self.needs_clean_set:
            return self._score_against(views, self.reference(views))
        if self.kind == "mean_state_cosine":
            return mean_state_cosine(views)
        path = features.state_paths(views, self.n_points)  # (n, n_points, d_s)
        flat = path.reshape(-1, path.shape[2])
        scale = flat.std(axis=0)
        # z-score, centre on the mean trajectory, square: in place, the array is large at 10^5 demos.
        path /= np.where(scale > 0, scale, 1.0)  # the pool-wide shift cancels against the mean trajectory
        path -= path.mean(axis=0)
        np.square(path, out=path)
        return -np.sqrt(path.sum(axis=2)).mean(axis=1)

    def _score_against(self, views: Sequence[DemoView], reference: Sequence[DemoView]) -> np.ndarray:
        """The same distance, to the reference demos' mean path in the reference's own scale."""
        if self.kind == "mean_state_cosine":
            return mean_state_cosine(views, reference)
        ref = features.state_paths(reference, self.n_points)
        scale = ref.reshape(-1, ref.shape[2]).std(axis=0)
        scale = np.where(scale > 0, scale, 1.0)
        path = (features.state_paths(views, self.n_points) - ref.mean(axis=0)) / scale
        return -np.sqrt(np.square(path).sum(axis=2)).mean(axis=1)


def mean_state_cosine(views: Sequence[DemoView], reference: Sequence[DemoView] | None = None) -> np.ndarray:
    """(n,) cosine of each demo's mean state with the pool's mean of those (0 for a zero vector)."""

    def mean_states(part: Sequence[DemoView]) -> np.ndarray:
        return features.per_chunk(part, lambda chunk: features.mean(features.states(chunk)))

    means = mean_states(views)
    centre = (means if reference is None else mean_states(reference)).mean(axis=0)
    norms = np.linalg.norm(means, axis=1) * np.linalg.norm(centre)
    return np.divide(means @ centre, norms, out=np.zeros(len(means)), where=norms > 0)
