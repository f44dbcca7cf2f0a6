"""Jerk: minus the mean squared third derivative of the end-effector position, higher = smoother.

A steady hand moves with little jerk; tremor, noisy actions and sudden detours add it. The
third derivative is taken by finite differences at the control rate, so the score is in
(m/s^3)^2 with its sign flipped: 0 is a perfectly smooth path, more negative is jerkier.

The score of a demo reads that demo's states alone, so it does not depend on which other
demos are in the pool or on their order (the study's interface rule).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from study.data.demos import DemoView

MIN_STEPS = 4  # a third difference needs four positions


@dataclass
class Jerk:
    """Score = -mean_t |d^3 p / dt^3|^2, p = states[:, ee_columns]."""

    name: str = "jerk"
    rate_hz: float = 20.0
    ee_columns: Sequence[int] = (0, 1, 2)

    def __post_init__(self) -> None:
        self.ee_columns = tuple(int(c) for c in self.ee_columns)
        if not self.rate_hz > 0:
            raise ValueError(f"metric.rate_hz={self.rate_hz} is out of range: allowed > 0")
        if not self.ee_columns or min(self.ee_columns) < 0:
            raise ValueError(
                f"metric.ee_columns={list(self.ee_columns)} is out of range: "
                "allowed a non-empty list of state column indices >= 0"
            )

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        return np.array([self._score_one(v) for v in views], dtype=np.float64)

    def _score_one(self, view: DemoView) -> float:
        if view.length < MIN_STEPS:
            raise ValueError(f"jerk needs demos of T >= {MIN_STEPS} steps, got T={view.length}")
        if max(self.ee_columns) >= view.states.shape[1]:
            raise ValueError(
                f"metric.ee_columns={list(self.ee_columns)} is out of range for states "
                f"with {view.states.shape[1]} columns"
            )
        position = view.states[:, self.ee_columns]
        jerk = np.diff(position, n=3, axis=0) * self.rate_hz**3
        return -float(np.mean(np.sum(jerk**2, axis=1)))
