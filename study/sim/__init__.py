"""Stage 1, the world: a batched pick-and-place simulator and its scripted expert."""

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
    SimState,
)
from study.sim.expert import Phase, ScriptedExpert

__all__ = [
    "ACTION_DIM",
    "ACTION_NAMES",
    "EE_ORIENTATION",
    "EE_POSITION",
    "GRIPPER",
    "GRIPPER_TARGET",
    "OBJECT_POSITION",
    "OBS_DIM",
    "STATE_DIM",
    "Phase",
    "PickPlaceEnv",
    "ScriptedExpert",
    "SimConfig",
    "SimState",
]
