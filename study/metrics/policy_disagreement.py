"""Policy disagreement: an ensemble's spread on a demo's states, combined with its error.

M small BC models are trained on bootstrap resamples of the demos (drawn in
content order, so the draw ignores view order; `learned.MLPEnsemble` trains
them together). On every step of a demo, in z-scored action units,

    sigma_t = (1 / d_a) sum_j std_m pi_m(s_t, t)_j          how much the members disagree
    l_t     = || mean_m pi_m(s_t, t) - a_t ||_2^2             how far the demo is from their consensus
    c_t     = 1 - min(l_t / lambda, 1)   if sigma_t < eta     familiar state: the action must agree
              1                          otherwise           novel state: nothing to disagree with
    score_i = (1 / T_i) sum_t c_t

This is the compatibility measure of Gandhi et al. 2023, "Eliciting
Compatible Demonstrations for Multi-Human Imitation Learning" (CoRL), used as
the `compatibility` baseline of the DemInf repository (Hejna et al. 2025).
Two deliberate differences from that code: its `else` branch returns the raw
loss l_t where Gandhi et al. score a novel state as fully compatible (1), and
we follow the paper, so the score is bounded and higher is always better; and
its novelty threshold eta = 0.05 is in its own action units, where ours is the
`novelty_quantile` of sigma over the pool's steps, so that the rule does not
depend on how well the members happen to agree. lambda = `loss_tolerance` is
its 4, in the same z-scored units as its normalised actions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from study.data.demos import DemoView
from study.metrics import learned
from study.metrics.base import MetricError, require, require_int, require_pool
from study.metrics.registry import register_metric


def bootstrap_rows(group: np.ndarray, owner: np.ndarray, members: int, seed: int) -> list[np.ndarray]:
    """Rows of each member's bootstrap resample of the distinct demos (a demo drawn twice counts twice)."""
    rng = np.random.default_rng(seed)
    n_groups = group.max() + 1
    rows_of_group = np.argsort(group[owner], kind="stable")
    bounds = np.concatenate([[0], np.cumsum(np.bincount(group[owner], minlength=n_groups))])
    out = []
    for _ in range(members):
        drawn = rng.integers(0, n_groups, size=n_groups)
        out.append(np.concatenate([rows_of_group[bounds[g] : bounds[g + 1]] for g in drawn]))
    return out


@register_metric(order=9)
@dataclass
class PolicyDisagreement:
    """Mean per-step compatibility of a demo with a bootstrap ensemble of BC models."""

    name: str = "policy_disagreement"
    label: ClassVar[str] = "policy disagreement"
    family: ClassVar[str] = "policy-aware"
    members: int = 5
    novelty_quantile: float = 0.9
    loss_tolerance: float = 4.0
    training: learned.Training = field(default_factory=learned.Training)  # or a mapping of its fields
    seed: int = 0

    def __post_init__(self) -> None:
        self.members = require_int("members", self.members, 2)
        require(0 < self.novelty_quantile <= 1, "novelty_quantile", self.novelty_quantile, "(0, 1]")
        require(self.loss_tolerance > 0, "loss_tolerance", self.loss_tolerance, "> 0")
        self.seed = require_int("seed", self.seed, 0)
        self.training = learned.Training.of(self.training, learned.Training())

    def check_pool_size(self, pool_size: int) -> None:
        """Bootstrap resamples of a single demo are all that demo: nothing to disagree about."""
        require_pool(pool_size, 2, f"metric {self.name!r} (a bootstrap ensemble of its demos)")

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        order, group = learned.content_order(views)
        if group.max() + 1 < 2:
            raise MetricError(
                f"metric {self.name!r}: the pool has {group.max() + 1} distinct demo(s); a bootstrap "
                f"ensemble of metric.members={self.members} needs at least 2 to disagree: score a larger pool"
            )
        steps = learned.step_rows(views, order)
        rows = bootstrap_rows(group, steps.owner, self.members, self.seed)
        pred = learned.fit_predict(steps, rows, self.training, self.seed, self.name)  # (members, N, d_a)
        spread = pred.std(axis=0).mean(axis=1)
        loss = np.square(pred.mean(axis=0) - steps.y).sum(axis=1)
        eta = np.quantile(spread, self.novelty_quantile)
        familiar = spread < eta if self.novelty_quantile < 1 else np.ones(len(spread), dtype=bool)
        compatibility = np.where(familiar, 1.0 - np.minimum(loss / self.loss_tolerance, 1.0), 1.0)
        return learned.per_view_mean(compatibility, steps.owner, len(views))
