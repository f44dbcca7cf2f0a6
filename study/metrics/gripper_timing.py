"""Gripper timing: when a demo first lets go after it grasped, as a share of its length.

The follow-up study's structural-aware score (haptal-curate's `gripper_timing`): a demo that
drops its block during the carry reopens the gripper early, a clean one only at the goal. With
the closure c_t in [0, 1] (0 open, 1 closed) of the measured fingers (`signal=state`) or of the
command (`signal=action`),

    t_close = the first step with c_t >= open_threshold after a step with c_t < open_threshold
    t_open  = the first step after t_close with c_t < open_threshold
    score   = t_open / T,   or 1.0 if the gripper never reopens (or never closes)

A close counts only after the gripper was open: Fetch's fingers read closed at reset, before
the expert opens them.

so higher = released later. A command whose open end is not 0 (Fetch's fingers open at +1 and
close at -1) is mapped to a closure by `action_open` and `action_closed`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from study.checks import is_index
from study.data.demos import DemoView
from study.metrics.base import require
from study.metrics.registry import register_metric

SIGNALS = ("state", "action")
COLUMN_OPTIONS = ("state_column", "action_column", "action_open", "action_closed")  # a testbed's, per layout


def release_share(closure: np.ndarray, open_threshold: float) -> float:
    """t_open / T of one closure profile (T,), 1.0 where the gripper never closes and reopens."""
    closed = np.asarray(closure, dtype=np.float64) >= open_threshold
    opened = np.flatnonzero(~closed)
    if opened.size == 0:
        return 1.0  # never open: nothing to release
    grasps = np.flatnonzero(closed[opened[0] :])
    if grasps.size == 0:
        return 1.0  # never closes after opening
    t_close = opened[0] + grasps[0]
    releases = np.flatnonzero(~closed[t_close:])
    return 1.0 if releases.size == 0 else float(t_close + releases[0]) / len(closed)


@register_metric(order=12)
@dataclass
class GripperTiming:
    """First reopening after the first close, over the episode length; higher = released later."""

    name: str = "gripper_timing"
    label: ClassVar[str] = "gripper timing"
    family: ClassVar[str] = "structural-aware"
    signal: str = "state"  # state: the measured finger closure; action: the commanded one
    state_column: int = 6  # the closure's state column (0 open .. 1 closed)
    action_column: int = 6  # the command's action column
    action_open: float = 0.0  # the command value that opens the fingers
    action_closed: float = 1.0  # the command value that closes them
    open_threshold: float = 0.25  # a closure below this counts as open

    def __post_init__(self) -> None:
        require(self.signal in SIGNALS, "signal", self.signal, " | ".join(SIGNALS))
        for key in ("state_column", "action_column"):
            require(
                is_index(getattr(self, key)) and not isinstance(getattr(self, key), bool),
                key,
                getattr(self, key),
                "a column index >= 0",
            )
            setattr(self, key, int(getattr(self, key)))
        require(
            self.action_open != self.action_closed,
            "action_closed",
            self.action_closed,
            f"a value other than action_open={self.action_open}",
        )
        require(0 < self.open_threshold < 1, "open_threshold", self.open_threshold, "in (0, 1)")

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        return np.array([release_share(self.closure(v), self.open_threshold) for v in views])

    def closure(self, view: DemoView) -> np.ndarray:
        """(T,) the closure profile the score reads: 0 open, 1 closed."""
        data, column = (
            (view.states, self.state_column) if self.signal == "state" else (view.actions, self.action_column)
        )
        if column >= data.shape[1]:
            raise ValueError(
                f"metric.{self.signal}_column={column} is out of range for {self.signal}s with "
                f"{data.shape[1]} columns"
            )
        if self.signal == "state":
            return data[:, column]
        return (data[:, column] - self.action_open) / (self.action_closed - self.action_open)


def default_columns() -> dict[str, float]:
    """The column options at their defaults (the NumPy testbed's layout)."""
    return {key: getattr(GripperTiming, key) for key in COLUMN_OPTIONS}
