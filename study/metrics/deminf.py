"""DemInf: how much a demo's actions say about its states, by a per-sample KSG estimate.

Hejna, Mirchandani, Balakrishna, Xie, Wahid, Sadigh (2025), "Robot Data
Curation with Mutual Information Estimators" (Demonstration Information).
A demo whose actions are predictable from its states (and vice versa) adds
mutual information I(S; A) to the pool; noisy or inconsistent actions lower
it. With z_s, z_a low-dimensional embeddings of each step's state and action,
the KSG estimator (Kraskov, Stoegbauer, Grassberger 2004, estimator 1) gives
sample t its own share of I(S; A):

    eps_k(t) = distance to the k-th nearest other sample in the joint space,
               under the max-norm ||(z_s, z_a)|| = max(|z_s|_inf, |z_a|_inf)
    n_s(t), n_a(t) = samples (itself included) strictly within eps_k(t) in z_s, in z_a
    i(t)     = -(1 / |K|) sum_{k in K} [psi(n_s(t)) + psi(n_a(t))]      (+ constants)

Per-sample values are clipped to their 1st..99th percentiles over the pool
(as DemInf does before averaging) and averaged over each demo's steps;
higher = more informative = better. Like the DemInf code, K = {5, 6, 7}.

Embedding. DemInf embeds with a small VAE per modality. Our states and
actions are already low-dimensional, so the default (`embedding: pca`) is
simpler: z-score each column over the pool, then project onto the top
`latent_dim` principal components, whitened (each unit variance, so each
latent axis weighs alike under the max-norm). `embedding: vae` trains the
VAE of `study.metrics.vae` instead (posterior means as the embedding); the
two were compared when the metric was built. Neighbours are searched over the
whole pool with a KD-tree (DemInf searches within random batches of 1024, a
cost saving a 4*10^4-step pool does not need).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from scipy.special import digamma
from sklearn.neighbors import KDTree

from study.data.demos import DemoView
from study.metrics import learned
from study.metrics.base import MetricError, require, require_int
from study.metrics.registry import register_metric
from study.metrics.vae import vae_embedding

EMBEDDINGS = ("pca", "vae")


def pca_embedding(data: np.ndarray, latent_dim: int) -> np.ndarray:
    """(N, min(latent_dim, d)) whitened principal components of the z-scored columns of `data`."""
    z = (data - data.mean(axis=0)) / np.maximum(data.std(axis=0), learned.STD_FLOOR)
    _, sv, vt = np.linalg.svd(z, full_matrices=False)
    keep = min(latent_dim, z.shape[1])
    scale = np.maximum(sv[:keep] / np.sqrt(len(z)), 1e-12)
    # Fix each component's sign by its largest loading, so the embedding is unique.
    sign = np.sign(vt[np.arange(keep), np.abs(vt[:keep]).argmax(axis=1)])
    return (z @ (vt[:keep].T * sign)) / scale


def ksg_per_sample(z_s: np.ndarray, z_a: np.ndarray, ks: Sequence[int]) -> np.ndarray:
    """(N,) minus the mean over ks of psi(n_s) + psi(n_a), max-norm everywhere (KSG estimator 1)."""
    joint = np.concatenate([z_s, z_a], axis=1)
    distance, _ = KDTree(joint, metric="chebyshev").query(joint, k=max(ks) + 1)  # column 0: itself
    trees = [KDTree(z, metric="chebyshev") for z in (z_s, z_a)]
    total = np.zeros(len(joint))
    for k in ks:
        # "Strictly within": the largest radius below eps. A sample always counts itself, even
        # where eps is 0 (more than k exact twins), so psi never sees 0.
        radius = np.nextafter(distance[:, k], 0.0)
        for tree, z in zip(trees, (z_s, z_a), strict=True):
            count = tree.query_radius(z, radius, count_only=True)
            total += digamma(np.maximum(count, 1))
    return -total / len(ks)


@register_metric(order=10)
@dataclass
class DemInf:
    """Mean over a demo's steps of the per-sample KSG estimate of I(state; action)."""

    name: str = "deminf"
    label: ClassVar[str] = "DemInf (KSG MI)"
    family: ClassVar[str] = "policy-aware"
    embedding: str = "vae"
    latent_dim: int = 4
    ks: Sequence[int] = field(default_factory=lambda: [5, 6, 7])
    clip: float = 0.01
    seed: int = 0  # the VAE's initialisation and minibatches; the PCA embedding uses none

    def __post_init__(self) -> None:
        require(self.embedding in EMBEDDINGS, "embedding", self.embedding, f"one of {list(EMBEDDINGS)}")
        self.latent_dim = require_int("latent_dim", self.latent_dim, 1)
        self.ks = [require_int("ks", k, 1) for k in self.ks]
        require(len(self.ks) >= 1, "ks", self.ks, "a non-empty list of integers >= 1")
        require(0 <= self.clip < 0.5, "clip", self.clip, "[0, 0.5)")
        self.seed = require_int("seed", self.seed, 0)

    def embed(self, data: np.ndarray) -> np.ndarray:
        if self.embedding == "pca":
            return pca_embedding(data, self.latent_dim)
        return vae_embedding(data, self.latent_dim, self.seed, self.name)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        order, _ = learned.content_order(views)
        steps = sum(v.length for v in views)
        if steps <= max(self.ks):
            raise MetricError(
                f"metric {self.name!r}: the pool has {steps} steps in all, too few for "
                f"metric.ks={self.ks} neighbours: lower metric.ks or score a larger pool"
            )
        chosen = [views[i] for i in order]
        states = np.concatenate([v.states for v in chosen])
        actions = np.concatenate([v.actions for v in chosen])
        info = ksg_per_sample(self.embed(states), self.embed(actions), self.ks)
        if self.clip > 0:
            info = np.clip(info, *np.quantile(info, [self.clip, 1 - self.clip]))
        owner = np.repeat(order, [v.length for v in chosen])
        return learned.per_view_mean(info, owner, len(views))
