"""Entropy: how spread out a demo's actions are over time.

    score = (1 / d_a) sum_j std_t(a_{t, j})        (population std, ddof 0)

The standard deviation stands in for the entropy of the action distribution
(for a Gaussian, H = 0.5 log(2 pi e sigma^2) is monotone in sigma). The sign
follows the curation papers that use it as a diversity signal: MORE spread
scores HIGHER, i.e. exploratory demos are kept. As a defect detector this is
inverted on purpose: action noise and tremor raise the spread, so they score
as *better* demos. The audit reports that as AUROC < 0.5 rather than hiding it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from study.data.demos import DemoView
from study.metrics import features


@dataclass
class Entropy:
    """Mean over action dimensions of the per-dimension std over time; higher = more spread."""

    name: str = "entropy"
    label: ClassVar[str] = "entropy"
    family: ClassVar[str] = "action-only"

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        return features.per_chunk(views, lambda part: features.std(features.actions(part)).mean(axis=1))
