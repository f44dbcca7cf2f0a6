"""Entropy: how spread out a demo's actions are over time.

    score = sign (1 / |J|) sum_{j in J} std_t(a_{t, j}) / s_j        (population std, ddof 0)

The standard deviation stands in for the entropy of the action distribution
(for a Gaussian, H = 0.5 log(2 pi e sigma^2) is monotone in sigma). By default
(`sign=+1`) the sign follows the curation papers that use it as a diversity
signal: MORE spread scores HIGHER, so exploratory demos are kept. As a defect
detector this is inverted on purpose: action noise and tremor raise the spread,
so they score as *better* demos, and the audit reports AUROC < 0.5 rather than
hiding it. The paper leaves three choices open, each an option here:
- `action_columns` J: every action column (default), or a subset; on the study's
  testbed the 0/1 gripper command (std ~0.5) dwarfs the translation deltas (<= 0.02)
  unless it is left out;
- `sign`: +1 (spread = diversity) or -1 (spread = inconsistency, the seed paper's code);
- `normalise`: divide each column's std by its mean over the pool (s_j), so every
  column counts equally whatever its units (default off: s_j = 1).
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


@register_metric(order=2, paper=True)
@dataclass
class Entropy:
    """Mean over action columns of the per-column std over time; sign +1: more spread scores higher."""

    name: str = "entropy"
    label: ClassVar[str] = "entropy"
    family: ClassVar[str] = "action-only"
    action_columns: Sequence[int] | None = None
    sign: int = 1
    normalise: bool = False

    def __post_init__(self) -> None:
        self.action_columns = require_columns("action_columns", self.action_columns)
        require(self.sign in (1, -1), "sign", self.sign, "1 or -1")

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        def spread(part: Sequence[DemoView]) -> np.ndarray:
            acts = features.columns(features.actions(part), self.action_columns, "metric.action_columns")
            return features.std(acts)

        per_column = features.per_chunk(views, spread)
        if self.normalise:
            scale = per_column.mean(axis=0)
            per_column = per_column / np.where(scale > 0, scale, 1.0)
        return self.sign * per_column.mean(axis=1)
