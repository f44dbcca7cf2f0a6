"""A task from outside the study: pick and place onto a goal 10 cm nearer the block's side.

All a task needs is this module and `conf/task/near.yaml`; nothing in `study/` names it."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

from study.checks import ConfigError
from study.testbed import NumpyTestbed, Testbed, register_task


@register_task
class Near:
    name: ClassVar[str] = "near"

    def build(self, testbed: Testbed, options: Any) -> Testbed:
        if not isinstance(testbed, NumpyTestbed):
            raise ConfigError(f"task=near is defined on the NumPy testbed only, not testbed={testbed.name}")
        shift = float((options or {}).get("shift", 0.1))
        x, y = testbed.sim.goal
        return type(testbed)(
            dataclasses.replace(testbed.sim, goal=(x - shift, y))
        )  # its key follows the goal
