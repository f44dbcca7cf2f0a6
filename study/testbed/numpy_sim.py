"""The NumPy pick-and-place proxy (`study.sim`) as a testbed: the study's first and default one."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any, ClassVar

import numpy as np

from study.sim.env import (
    ACTION_DIM,
    ACTION_NAMES,
    EE_ORIENTATION,
    EE_POSITION,
    GRIPPER,
    GRIPPER_TARGET,
    OBJECT_POSITION,
    OBS_DIM,
    STATE_DIM,
    PickPlaceEnv,
    SimConfig,
)
from study.sim.expert import ScriptedExpert
from study.testbed.interface import Layout, PoolFiles, Scene
from study.testbed.registry import register_testbed

LAYOUT = Layout(
    state_dim=STATE_DIM,
    obs_dim=OBS_DIM,
    action_dim=ACTION_DIM,
    ee_position=EE_POSITION,
    gripper=GRIPPER,
    object_position=OBJECT_POSITION,
    goal=None,  # one fixed goal for every episode (SimConfig.goal)
    gripper_target=GRIPPER_TARGET,
    gripper_open=0.0,
    gripper_closed=1.0,
    translation=slice(0, 3),
    rotation=EE_ORIENTATION,
    translation_unit=1.0,  # actions are metres per step
    action_names=ACTION_NAMES,
)

EYE = ((-0.12, -0.56, 0.30), (-0.02, 0.0, 0.06))  # in front of the table, a little to the left, above

# robomimic observation keys of a state, in column order (their sorted order too), and their axes.
STATE_KEYS = {
    "ee_pos": EE_POSITION,
    "ee_rot": EE_ORIENTATION,
    "gripper": slice(GRIPPER, GRIPPER + 1),
    "object_pos": OBJECT_POSITION,
}
AXES = {
    "ee_pos": ("x", "y", "z"),
    "ee_rot": ("roll", "pitch", "yaw"),
    "gripper": ("",),
    "object_pos": ("x", "y", "z"),
}


@register_testbed
class NumpyTestbed:
    """`PickPlaceEnv` and `ScriptedExpert` under one `SimConfig`."""

    name: ClassVar[str] = "numpy"
    layout: ClassVar[Layout] = LAYOUT

    def __init__(self, sim: SimConfig) -> None:
        self.sim = sim
        self.horizon = sim.horizon
        self.dt = sim.dt
        self.rest_height = sim.object_half_height
        # the closure under which the fingers let go; a binary gripper's executed command is 0 or 1
        self.release_threshold: float | None = sim.contact_closure
        self._env = PickPlaceEnv(sim)

    @classmethod
    def build(cls, options: None, physics: SimConfig) -> NumpyTestbed:
        """Its physics are the `sim` group's; it has no options of its own."""
        return cls(physics)

    def key(self) -> dict[str, Any]:
        return {"sim": asdict(self.sim)}  # the key pools had before there were testbeds

    def __eq__(self, other: object) -> bool:  # two testbeds are the same world if they build the same pools
        return type(other) is type(self) and other.key() == self.key()

    def __hash__(self) -> int:
        return hash(repr(self.key()))

    def sample_starts(self, rng: np.random.Generator, batch: int) -> np.ndarray:
        return self._env.sample_objects(rng, batch)

    def sample_noise(self, rng: np.random.Generator, batch: int) -> np.ndarray:
        return self._env.sample_noise(rng, batch)

    def env(self) -> PickPlaceEnv:
        return PickPlaceEnv(self.sim)

    def expert(self) -> ScriptedExpert:
        return ScriptedExpert(self.sim)

    def scene(self) -> Scene:
        s = self.sim
        goal = (*s.goal, s.workspace_low[2])
        return Scene(s.workspace_low, s.workspace_high, goal, s.goal_radius, EYE)

    def pool_files(self) -> PoolFiles:
        # robomimic names no env type for a custom simulator; 2 (gym) is the generic one. Training
        # works from the file alone; rollouts need this testbed's simulator.
        env_args = {
            "env_name": "DemoAuditPickPlace",
            "type": 2,
            "env_kwargs": {"control_freq": 1.0 / self.dt, **asdict(self.sim)},
        }
        return PoolFiles(
            state_keys=STATE_KEYS,
            axes=AXES,
            task="pick up the block and place it in the goal disc",
            robot="demo-audit pick-and-place arm (simulated)",
            env_args=env_args,
        )
