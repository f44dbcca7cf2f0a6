"""Length: the number of steps T, higher = better.

A demo cut short (lost tracking, an operator who stopped early) usually
misses the end of the task, so the longer of two demos is taken as the more
complete one. It cannot see anything but the cut: every full-length demo ties.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from study.data.demos import DemoView


@dataclass
class Length:
    """Score = T, the number of recorded steps."""

    name: str = "length"
    label: ClassVar[str] = "length"
    family: ClassVar[str] = "action-only"

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        return np.array([v.length for v in views], dtype=np.float64)
