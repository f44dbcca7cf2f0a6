"""A testbed from outside the study: the NumPy proxy under another name, with a horizon of its own.

All a testbed needs is this module and `conf/testbed/toy.yaml`; nothing in `study/` names it."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

from study.testbed import NumpyTestbed, SimConfig, register_testbed


@dataclass
class ToyOptions:
    horizon: int = 60  # steps per episode: shorter than the proxy's 100

    def __post_init__(self) -> None:
        if self.horizon < 40:
            raise ValueError(f"testbed.options.horizon={self.horizon} is out of range: allowed >= 40")


@register_testbed
class ToyTestbed(NumpyTestbed):
    name: ClassVar[str] = "toy"
    Options: ClassVar[type] = ToyOptions

    @classmethod
    def build(cls, options: ToyOptions | None, physics: SimConfig) -> ToyTestbed:
        return cls(dataclasses.replace(physics, horizon=(options or ToyOptions()).horizon))
