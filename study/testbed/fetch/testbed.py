"""The Fetch testbed as one class: episodes from reset seeds, the scripted expert, the env's success."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any, ClassVar

import numpy as np

from study.testbed.fetch.config import FetchConfig
from study.testbed.fetch.env import LAYOUT, SEED_HIGH, FetchBatch, fetch_env
from study.testbed.fetch.expert import FetchExpert
from study.testbed.interface import Layout, Scene
from study.testbed.registry import register_testbed

SCENE_MARGIN = 0.05  # the recording's box reaches past the block and goal ranges by 5 cm (m)
AIR = 0.45  # the env draws goals up to 45 cm above the table
EYE_OFFSET = (-0.9, 0.0, 0.5)  # the camera behind the robot's base, looking over the table


@register_testbed
class FetchTestbed:
    """Fetch episodes from reset seeds, the scripted expert, and the env's success test.

    Its goals move per episode and +1 opens the fingers, so the early-release signature (a fixed
    goal disc, a closure command in [0, 1]) is not defined on it, and its pools are not exported."""

    name: ClassVar[str] = "fetch"
    layout: ClassVar[Layout] = LAYOUT
    Options: ClassVar[type] = FetchConfig
    release_threshold: ClassVar[float | None] = None

    @classmethod
    def build(cls, options: FetchConfig | None, physics: Any) -> FetchTestbed:
        """From its options (MuJoCo loads here, when a job asks for it); the `sim` group is not its."""
        return cls(options if options is not None else FetchConfig())

    def __init__(self, config: FetchConfig) -> None:
        self.config = config
        env = fetch_env(config.env_id)
        self.horizon = config.horizon  # the env's own TimeLimit is `env.horizon` (50) steps
        self.dt = float(env.dt)
        self.rest_height = float(env.height_offset)

    def key(self) -> dict[str, Any]:
        return {"testbed": self.name, "fetch": asdict(self.config)}

    def __eq__(self, other: object) -> bool:  # two testbeds are the same world if they build the same pools
        return type(other) is type(self) and other.key() == self.key()

    def __hash__(self) -> int:
        return hash(repr(self.key()))

    def sample_starts(self, rng: np.random.Generator, batch: int) -> np.ndarray:
        """(B, 1) the env's reset seeds: block and goal are drawn by the env from each."""
        return rng.integers(0, SEED_HIGH, size=(batch, 1))

    def sample_noise(self, rng: np.random.Generator, batch: int) -> np.ndarray:
        return rng.normal(0.0, self.config.obs_noise, (batch, self.horizon, 3))

    def env(self) -> FetchBatch:
        return FetchBatch(self.config.env_id, self.horizon)

    def expert(self) -> FetchExpert:
        return FetchExpert(self.config, self.rest_height)

    def scene(self) -> Scene:
        env = fetch_env(self.config.env_id)
        reach = max(env.obj_range, env.target_range) + SCENE_MARGIN
        centre = env.initial_gripper_xpos
        table = self.rest_height - env.model.geom_size[-1][2]  # the block's bottom face rests on it
        low = (centre[0] - reach, centre[1] - reach, table)
        high = (centre[0] + reach, centre[1] + reach, table + AIR + SCENE_MARGIN)
        target = (float(centre[0]), float(centre[1]), float(table + SCENE_MARGIN))
        eye = tuple(float(t + d) for t, d in zip(target, EYE_OFFSET, strict=True))
        low, high = tuple(map(float, low)), tuple(map(float, high))
        return Scene(low, high, None, float(env.distance_threshold), (eye, target))

    def pool_files(self) -> None:
        return None
