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

Exact search costs O(n^2 d) time, about two minutes at n = 10^5. Pools larger
than `max_reference` are therefore searched against a seeded random subset of
`max_reference` demos (O(n m d)): the distances then measure density at the
subset's coarser scale, which changes scores but little of their ranking.
Pools up to `max_reference` (the study's pools are 400) are searched exactly.

The paper's feature space is open ("includes state-trajectory summaries"); `features`
picks it: `trajectory` (default, above), `state_summary` (each state column's mean and
std), or `state_action_summary` (those plus `features.abs_action_summary`, as the seed
paper's public code builds it; there the neighbours are clean demos, which reads the
labels, so here they are the pool's own).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from sklearn.neighbors import NearestNeighbors
from sklearn.preprocessing import StandardScaler

from study.data.demos import DemoView
from study.metrics import features
from study.metrics.base import require, require_int, require_pool
from study.metrics.reference import ReferenceFit
from study.metrics.registry import register_metric


def trajectory_features(views: Sequence[DemoView], n_points: int) -> np.ndarray:
    """(n, n_points d_s + 8 d_a) resampled states, flattened, then action summaries."""
    path = features.state_paths(views, n_points).reshape(len(views), -1)
    return np.concatenate([path, features.action_summary(views)], axis=1)


def state_action_summary(views: Sequence[DemoView]) -> np.ndarray:
    """(n, 2 d_s + 5 d_a) state means and stds, then action-magnitude summaries."""
    return np.concatenate([features.state_summary(views), features.abs_action_summary(views)], axis=1)


FEATURES = ("trajectory", "state_summary", "state_action_summary")


def mean_neighbour_distance(x: np.ndarray, k: int, reference: np.ndarray | None = None) -> np.ndarray:
    """(n,) mean distance from each row of x to its k nearest other rows of x[reference].

    `reference` (row indices, default all) needs more than k rows. Duplicates
    count as neighbours at distance 0; only a row's own entry is dropped.
    """
    n = len(x)
    reference = np.arange(n) if reference is None else reference
    distance, index = NearestNeighbors(n_neighbors=k + 1).fit(x[reference]).kneighbors(x)
    # Drop each row's own entry. A row outside the reference, or one with more than k exact
    # duplicates (ties at distance 0), may not find itself: then drop the farthest of the k + 1.
    own = reference[index] == np.arange(n)[:, None]
    own[~own.any(axis=1), -1] = True
    return distance[~own].reshape(n, k).mean(axis=1)


@register_metric(order=6, paper=True)
@dataclass
class KNN(ReferenceFit):
    """Minus the mean distance to the k nearest demos in standardised trajectory-feature space."""

    name: str = "knn"
    label: ClassVar[str] = "kNN"
    family: ClassVar[str] = "state-aware"
    k: int = 5
    n_points: int = 10
    max_reference: int = 10000
    seed: int = 0
    features: str = "trajectory"
    fit_on: str = "pool"  # pool: neighbours among the pool; clean_set: among clean demos (reference.py)

    def __post_init__(self) -> None:
        require(self.features in FEATURES, "features", self.features, " | ".join(FEATURES))
        self.check_fit_on()
        self.k = require_int("k", self.k, 1)
        self.n_points = require_int("n_points", self.n_points, 2)
        self.max_reference = require_int("max_reference", self.max_reference, self.k + 1)
        self.seed = require_int("seed", self.seed, 0)

    def check_pool_size(self, pool_size: int) -> None:
        """A demo's score is its mean distance to its k nearest other demos: the pool needs k + 1 (a
        smaller one would be scored with fewer neighbours than metric.k says, without a word)."""
        if self.needs_clean_set:  # the neighbours are clean demos, not the pool's: the pool needs two
            require_pool(pool_size, 2, f"metric {self.name!r} (distances to a demo's nearest other demos)")
            return
        require_pool(
            pool_size,
            self.k + 1,
            f"metric {self.name!r} with metric.k={self.k} (each demo's k nearest other demos)",
            fix="raise scale.pool_size or lower metric.k",
        )

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        if self.needs_clean_set:
            return self._score_against(views, self.reference(views))
        if len(views) < 2:
            raise ValueError(f"knn needs at least 2 demos to have a neighbour, got {len(views)}")
        z = StandardScaler().fit_transform(self._features(views))
        reference = None
        if len(views) > self.max_reference:
            rng = np.random.default_rng(self.seed)
            picks = rng.choice(len(views), self.max_reference, replace=False)
            reference = np.sort(features.canonical_order(z)[picks])  # the same demos in any input order
        return -mean_neighbour_distance(z, min(self.k, len(views) - 1), reference)

    def _score_against(self, views: Sequence[DemoView], reference: Sequence[DemoView]) -> np.ndarray:
        """Minus the mean distance to the k nearest reference demos, standardised on the reference."""
        fit = self._features(reference)
        scaler = StandardScaler().fit(fit)
        neighbours = NearestNeighbors(n_neighbors=min(self.k, len(reference))).fit(scaler.transform(fit))
        distance, _ = neighbours.kneighbors(scaler.transform(self._features(views)))
        return -distance.mean(axis=1)

    def _features(self, views: Sequence[DemoView]) -> np.ndarray:
        if self.features == "state_summary":
            return features.state_summary(views)
        if self.features == "state_action_summary":
            return state_action_summary(views)
        return trajectory_features(views, self.n_points)
