"""Ensemble: several per-demo signal metrics combined into one score.

    rank_mean (default):  score_i = sum_m w_m (rank_m(i) - 1) / (n - 1)
    zscore_mean:          score_i = sum_m w_m (s_m(i) - mean_m) / sd_m
    weighted_raw:         score_i = sum_m w_m s_m(i)        (raw values, units and all)

with rank_m the average-tie rank (1 = lowest) of demo i under member m and
w_m = 1 / |M| unless `weights` are given. Ranks and z-scores make each member
count equally whatever its units; raw values (the seed paper's public code,
0.5 smoothness + 0.3 length + 0.2 entropy) let the member of largest spread
decide. Members may be any registered metric that scores views alone (the follow-up's timing
ensemble: `members=[smoothness,gripper_timing] weights=[0.5,0.5] combine=weighted_raw`).
Default members are the metrics that judge a demo's own motion
(smoothness, entropy, length, iforest), not the pool-geometry ones (knn,
alignment) the ensemble is compared against; `member_params` sets a member's
own options (a reading's entropy without the gripper column, say). The ensemble
inherits entropy's sign: more action spread ranks higher, which pulls noisy and
trembling demos up.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from scipy.stats import rankdata

from study.checks import ConfigError
from study.data.demos import DemoView
from study.metrics.base import Metric, require, require_int
from study.metrics.entropy import Entropy
from study.metrics.gripper_timing import default_columns
from study.metrics.iforest import IForest
from study.metrics.length import Length
from study.metrics.registry import register_metric, registered
from study.metrics.smoothness import Smoothness

DEFAULT_MEMBERS = tuple(cls.name for cls in (Smoothness, Entropy, Length, IForest))
COMBINES = ("rank_mean", "zscore_mean", "weighted_raw")


def member_classes() -> dict[str, type]:
    """The metrics an ensemble may combine: every registered one that scores views alone (not an
    ensemble, not one that rolls policies out in the simulator)."""
    return {
        entry.name: entry.cls
        for entry in registered()
        if entry.cls is not Ensemble and not getattr(entry.cls, "needs_env", False)
    }


def zscore(scores: np.ndarray) -> np.ndarray:
    """(s - mean) / sd over the pool; all 0 where every demo ties."""
    sd = scores.std()
    return np.zeros_like(scores) if sd == 0 else (scores - scores.mean()) / sd


def rank_normalise(scores: np.ndarray) -> np.ndarray:
    """Average-tie ranks mapped to [0, 1]; a single demo (or all tied) sits at 0.5."""
    if len(scores) == 1:
        return np.full(1, 0.5)
    return (rankdata(scores) - 1.0) / (len(scores) - 1.0)


@register_metric(order=5, paper=True)
@dataclass
class Ensemble:
    """The members' scores combined (`combine`: rank mean, z-score mean or raw weighted sum)."""

    name: str = "ensemble"
    label: ClassVar[str] = "ensemble"
    family: ClassVar[str] = "action-only"
    members: Sequence[str] = DEFAULT_MEMBERS
    rate_hz: float = 20.0
    seed: int = 0
    combine: str = "rank_mean"
    weights: Sequence[float] | None = None
    member_params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    gripper_columns: Mapping[str, Any] = field(default_factory=default_columns)  # to a gripper_timing member

    def __post_init__(self) -> None:
        self.members = tuple(str(m) for m in self.members)
        choices = member_classes()
        require(
            len(self.members) >= 1
            and set(self.members) <= set(choices)
            and len(set(self.members)) == len(self.members),
            "members",
            list(self.members),
            f"a non-empty list of distinct names from {sorted(choices)}",
        )
        self.gripper_columns = dict(self.gripper_columns)
        require(self.rate_hz > 0, "rate_hz", self.rate_hz, "> 0")
        self.seed = require_int("seed", self.seed, 0)
        require(self.combine in COMBINES, "combine", self.combine, " | ".join(COMBINES))
        if self.weights is not None:
            self.weights = tuple(float(w) for w in self.weights)
            require(
                len(self.weights) == len(self.members), "weights", list(self.weights), "one weight per member"
            )
        self.member_params = {str(k): dict(v) for k, v in self.member_params.items()}
        require(
            set(self.member_params) <= set(self.members),
            "member_params",
            sorted(self.member_params),
            f"options of members only ({', '.join(self.members)})",
        )
        self._built = [self._member(m) for m in self.members]  # bad member options fail here, early

    def _member(self, name: str) -> Metric:
        shared = {
            "smoothness": {"rate_hz": self.rate_hz},
            "iforest": {"seed": self.seed},
            "gripper_timing": self.gripper_columns,
        }.get(name, {})
        try:
            return member_classes()[name](**(shared | self.member_params.get(name, {})))
        except TypeError as err:  # an option the member does not have
            raise ConfigError(f"metric.member_params.{name}: {err}") from err

    @property
    def member_metrics(self) -> tuple[Metric, ...]:
        """The members, built with their options (in `members` order)."""
        return tuple(self._built)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        return self.combined([m.score(views) for m in self._built])

    def combined(self, member_scores: Sequence[np.ndarray]) -> np.ndarray:
        """The ensemble score from its members' scores (in `members` order)."""
        return self.weighted([self.transformed(s) for s in member_scores])

    def transformed(self, scores: np.ndarray) -> np.ndarray:
        """One member's scores as `combine` reads them: ranks in [0, 1], z-scores, or raw values."""
        if self.combine == "weighted_raw":
            return np.asarray(scores, dtype=np.float64)
        if self.combine == "zscore_mean":
            return zscore(np.asarray(scores, dtype=np.float64))
        return rank_normalise(scores)

    def weighted(self, parts: Sequence[np.ndarray]) -> np.ndarray:
        """The weighted mean (equal weights unless `weights`) of the members' transformed scores."""
        if self.weights is None:
            return np.mean(parts, axis=0)
        return np.sum([w * p for w, p in zip(self.weights, parts, strict=True)], axis=0)
