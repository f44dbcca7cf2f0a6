"""kNN density: how close a demo lies to its nearest neighbours in the pool.

Each demo becomes one vector: its state trajectory resampled to `n_points`
normalised times and flattened (where the arm and object went), followed by
`features.action_summary` (how it was driven). Features are z-scored across
the pool (a zero-variance feature stays at 0), then

    score_i = -(1 / k) sum_{j in N_k(i)} || z_i - z_j ||_2

with N_k(i) the k nearest other demos (Ramaswamy, Rastogi, Shim 2000 use the
k-th distance; the mean is less sensitive to one close twin). A demo off the
pool's manifold, in state space even with ordinary actions, scores low.
`NearestNeighbors` keeps memory at O(n k) (chunked brute force in high d).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sklearn.neighbors import NearestNeighbors
from sklearn.preprocessing import StandardScaler

from study.demos import DemoView
from study.metrics import features
from study.metrics.base import require_int


def trajectory_features(views: Sequence[DemoView], n_points: int) -> np.ndarray:
    """(n, n_points d_s + 8 d_a) resampled states, flattened, then action summaries."""
    path = features.resample(features.states(views), n_points).reshape(len(views), -1)
    return np.concatenate([path, features.action_summary(views)], axis=1)


def mean_neighbour_distance(x: np.ndarray, k: int) -> np.ndarray:
    """(n,) mean distance from each row to its k nearest other rows (duplicates count as neighbours)."""
    n = len(x)
    distance, index = NearestNeighbors(n_neighbors=k + 1).fit(x).kneighbors(x)
    # Drop each row's own entry. With more than k exact duplicates a row may not find
    # itself among the k + 1 (ties at distance 0); then drop the last, also at distance 0.
    own = index == np.arange(n)[:, None]
    own[~own.any(axis=1), -1] = True
    return distance[~own].reshape(n, k).mean(axis=1)


@dataclass
class KNN:
    """Minus the mean distance to the k nearest demos in standardised trajectory-feature space."""

    name: str = "knn"
    k: int = 5
    n_points: int = 10

    def __post_init__(self) -> None:
        self.k = require_int("k", self.k, 1)
        self.n_points = require_int("n_points", self.n_points, 2)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        if len(views) < 2:
            raise ValueError(f"knn needs at least 2 demos to have a neighbour, got {len(views)}")
        z = StandardScaler().fit_transform(trajectory_features(views, self.n_points))
        return -mean_neighbour_distance(z, min(self.k, len(views) - 1))
