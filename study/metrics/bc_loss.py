"""BC loss: how badly a policy trained on the other demos predicts this demo's actions.

The demos are split into k folds (a seeded shuffle of the demos in content
order, so the split ignores the order views arrive in); for each fold a small
BC model (`learned.MLPEnsemble`, one member per fold, trained together) is
fitted on the other k - 1 folds, and each held-out demo is scored by

    score_i = -(1 / T_i) sum_t || pi_{-f(i)}(s_t, t) - a_t ||_2^2

in z-scored action units: higher error = a demo the rest of the pool does
not explain = worse. Cross-fitting keeps a model from being judged on demos it
memorised. This is the `l2` baseline of the DemInf repository (Hejna et al.
2025, "Robot Data Curation with Mutual Information Estimators") and CUPID's
"policy loss" baseline (Agia et al. 2025, "CUPID: Curating Data your Robot
Loves with Influence Functions"), made held-out.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from study.data.demos import DemoView
from study.metrics import learned
from study.metrics.base import MetricError, require_int, require_pool
from study.metrics.registry import register_metric


def fold_of(group: np.ndarray, folds: int, seed: int) -> np.ndarray:
    """(n,) fold of each view: distinct contents dealt round-robin in a seeded shuffle."""
    shuffled = np.random.default_rng(seed).permutation(group.max() + 1)
    return shuffled[group] % folds


@register_metric(order=8)
@dataclass
class BCLoss:
    """Minus the held-out per-step action error of a BC model cross-fitted over k folds."""

    name: str = "bc_loss"
    label: ClassVar[str] = "BC loss (held-out)"
    family: ClassVar[str] = "policy-aware"
    folds: int = 5
    training: learned.Training = field(default_factory=learned.Training)  # or a mapping of its fields
    seed: int = 0

    def __post_init__(self) -> None:
        self.folds = require_int("folds", self.folds, 2)
        self.seed = require_int("seed", self.seed, 0)
        self.training = learned.Training.of(self.training, learned.Training())

    def check_pool_size(self, pool_size: int) -> None:
        """Each of the k folds is held out in turn: the pool needs k demos at least."""
        who = f"metric {self.name!r} with metric.folds={self.folds}"
        require_pool(pool_size, self.folds, who, "raise scale.pool_size or lower metric.folds")

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        order, group = learned.content_order(views)
        if group.max() + 1 < self.folds:
            raise MetricError(
                f"metric {self.name!r}: the pool has {group.max() + 1} distinct demos, fewer than "
                f"metric.folds={self.folds}: lower metric.folds or score a larger pool"
            )
        steps = learned.step_rows(views, order)
        fold = fold_of(group, self.folds, self.seed)[steps.owner]
        rows = [np.flatnonzero(fold != f) for f in range(self.folds)]
        pred = learned.fit_predict(steps, rows, self.training, self.seed, self.name)  # (folds, N, d_a)
        held_out = pred[fold, np.arange(len(fold))]  # each row by the model that never saw it
        error = np.square(held_out - steps.y).sum(axis=1)
        return -learned.per_view_mean(error, steps.owner, len(views))
