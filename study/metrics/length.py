"""Length: how long a demo is, in one of two senses the paper's "trajectory length" can mean.

- `kind=steps` (default): the number of recorded steps T, higher = better. A demo cut
  short (lost tracking, an operator who stopped early) usually misses the end of the
  task, so the longer of two demos is taken as the more complete one; every
  full-length demo ties.
- `kind=action_path`: minus the path length in action space, -sum_t ||a_{t+1} - a_t||
  over `action_columns` (None = all), as the seed paper's public code defines it:
  a shorter, more direct action sequence scores higher.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from study.data.demos import DemoView
from study.metrics import features
from study.metrics.base import require, require_columns
from study.metrics.registry import register_metric

KINDS = ("steps", "action_path")


@register_metric(order=3, paper=True)
@dataclass
class Length:
    """Score = T (`kind=steps`) or minus the action-space path length (`kind=action_path`)."""

    name: str = "length"
    label: ClassVar[str] = "length"
    family: ClassVar[str] = "action-only"
    kind: str = "steps"
    action_columns: Sequence[int] | None = None

    def __post_init__(self) -> None:
        require(self.kind in KINDS, "kind", self.kind, " | ".join(KINDS))
        self.action_columns = require_columns("action_columns", self.action_columns)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        if self.kind == "steps":
            return np.array([v.length for v in views], dtype=np.float64)
        return features.per_chunk(views, self._path_length)

    def _path_length(self, part: Sequence[DemoView]) -> np.ndarray:
        acts = features.columns(features.actions(part), self.action_columns, "metric.action_columns")
        step = features.differences(acts)
        norms = features.Ragged(np.linalg.norm(step.data, axis=1, keepdims=True), step.lengths)
        return -features.total(norms)[:, 0]  # a one-step demo has no step: length 0
