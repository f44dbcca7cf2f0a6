"""Options of the Fetch testbed; `conf/testbed/fetch.yaml` gives the reason for each."""

from __future__ import annotations

from dataclasses import dataclass

from study.checks import require_all


@dataclass
class FetchConfig:
    env_id: str = "FetchPickAndPlace-v4"
    horizon: int = 50
    obs_noise: float = 0.03
    max_action: float = 1.0
    carry_action: float = 0.4
    gain: float = 10.0
    hover: float = 0.05
    tolerance: float = 0.01
    grasp_steps: int = 3

    def __post_init__(self) -> None:
        checks = {
            "horizon": (self.horizon >= 1, ">= 1"),
            "obs_noise": (self.obs_noise >= 0, ">= 0"),
            "max_action": (0 < self.max_action <= 1, "in (0, 1]"),
            "carry_action": (0 < self.carry_action <= 1, "in (0, 1]"),
            "gain": (self.gain > 0, "> 0"),
            "hover": (self.hover > 0, "> 0"),
            "tolerance": (self.tolerance > 0, "> 0"),
            "grasp_steps": (self.grasp_steps >= 1, ">= 1"),
        }
        require_all("testbed.options", self, checks)
