"""Stage 1, the world, behind one interface: the NumPy proxy (default) or MuJoCo's Fetch.

`SimConfig` is exported as the `sim` group's schema (the NumPy testbed's physics): code past
this stage holds a built `Testbed`, never the simulator's own types.
"""

from study.sim.env import SimConfig
from study.testbed.episode_end import EPISODE_ENDS, EpisodeEnd
from study.testbed.fetch import FetchTestbed
from study.testbed.interface import BatchEnv, BatchState, Expert, Layout, PoolFiles, Scene, Testbed
from study.testbed.numpy_sim import NumpyTestbed
from study.testbed.registry import TestbedConfig, make_testbed, register_testbed, registered_testbeds
from study.testbed.task import TaskConfig, register_task

__all__ = [
    "EPISODE_ENDS",
    "BatchEnv",
    "BatchState",
    "EpisodeEnd",
    "Expert",
    "FetchTestbed",
    "Layout",
    "NumpyTestbed",
    "PoolFiles",
    "Scene",
    "SimConfig",
    "Testbed",
    "TaskConfig",
    "TestbedConfig",
    "make_testbed",
    "register_task",
    "register_testbed",
    "registered_testbeds",
]
