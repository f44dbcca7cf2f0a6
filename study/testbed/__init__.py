"""Stage 1, the world, behind one interface: the NumPy proxy (default) or MuJoCo's Fetch."""

from study.testbed.episode_end import EPISODE_ENDS, EpisodeEnd
from study.testbed.interface import BatchEnv, BatchState, Expert, Layout, Scene, Testbed
from study.testbed.numpy_sim import NumpyTestbed
from study.testbed.registry import TESTBEDS, TestbedConfig, as_testbed, make_testbed

__all__ = [
    "EPISODE_ENDS",
    "TESTBEDS",
    "BatchEnv",
    "BatchState",
    "EpisodeEnd",
    "Expert",
    "Layout",
    "NumpyTestbed",
    "Scene",
    "Testbed",
    "TestbedConfig",
    "as_testbed",
    "make_testbed",
]
