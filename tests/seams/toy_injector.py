"""An injector from outside the study: a constant sideways drift of the commanded motion.

All an injector needs is this module and `conf/regime/bias.yaml`, which names it by import path."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from study.data.demos import DefectLabel
from study.data.injectors import RunRecord, register_injector

DRIFT = 0.004  # metres per step along y: 8 cm/s, well inside the arm's 0.4 m/s limit


@register_injector
class Bias:
    name: ClassVar[str] = "bias"
    after_run: ClassVar[bool] = False

    def plan(self, rows, params, testbed, rng, plan) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
        y = testbed.layout.translation.start + 1
        plan.offsets[rows, :, y] += DRIFT / testbed.layout.translation_unit
        return [{"drift": DRIFT} for _ in rows]

    def label(self, run: RunRecord, params: Any, rng: np.random.Generator) -> tuple[int, DefectLabel]:
        return run.length, DefectLabel(self.name, 0, run.length, run.record)
