"""Stage 1, the world: a batched pick-and-place simulator and its scripted expert."""

from study.sim.env import EE_POSITION, GRIPPER, GRIPPER_TARGET, OBJECT_POSITION, SimConfig

__all__ = ["EE_POSITION", "GRIPPER", "GRIPPER_TARGET", "OBJECT_POSITION", "SimConfig"]
