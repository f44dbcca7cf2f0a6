"""The `testbed` config group's schema and the one place a testbed is built from its name."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from study.checks import ConfigError, require
from study.sim.env import PickPlaceEnv, SimConfig
from study.testbed.episode_end import EpisodeEnd
from study.testbed.fetch import FetchConfig, FetchTestbed
from study.testbed.interface import Testbed
from study.testbed.numpy_sim import NumpyTestbed


@dataclass
class GripperColumns:
    """Where a testbed's demos record the fingers, for metrics that read them (gripper timing):
    the state column of the closure (0 open .. 1 closed), the command's action column and the
    command values that open and close. `make_testbed` checks them against the testbed's layout."""

    state_column: int = 6
    action_column: int = 6
    action_open: float = 0.0
    action_closed: float = 1.0


@dataclass
class TestbedConfig:
    """`conf/testbed/<name>.yaml`: which testbed, and the Fetch testbed's options if it is Fetch.

    The NumPy testbed's physics stay in the `sim` group (`conf/sim/`), as before there were two."""

    __test__ = False  # not a pytest test class, whatever its name
    name: str = "numpy"
    dt: float = 0.05  # seconds per control step: the sample period of the demos (metrics read a rate)
    fetch: FetchConfig | None = None
    gripper: GripperColumns = field(default_factory=GripperColumns)
    episode_end: str = "horizon"  # where recorded demos stop: horizon, or success (+ end_margin steps)
    end_margin: int = 5  # steps recorded after the success test first passes (episode_end=success)

    def __post_init__(self) -> None:
        require(self.name in TESTBEDS, "testbed.name", self.name, " | ".join(TESTBEDS))
        require(self.dt > 0, "testbed.dt", self.dt, "> 0")
        self.end  # noqa: B018  (its range checks, at composition)

    @property
    def end(self) -> EpisodeEnd:
        """Where this testbed's recorded demos stop."""
        return EpisodeEnd(self.episode_end, self.end_margin)


def _fetch(config: TestbedConfig, sim: SimConfig) -> Testbed:
    """Fetch (MuJoCo loads here, when a job asks for it, not on import)."""
    return FetchTestbed(config.fetch if config.fetch is not None else FetchConfig())


TESTBEDS: dict[str, Callable[[TestbedConfig, SimConfig], Testbed]] = {
    "numpy": lambda config, sim: NumpyTestbed(sim),
    "fetch": _fetch,
}


def make_testbed(config: TestbedConfig, sim: SimConfig) -> Testbed:
    """The testbed `config.name` names; `sim` is the NumPy testbed's physics. Its control period
    must be `config.dt`, the one the metrics are configured with."""
    testbed = TESTBEDS[config.name](config, sim)
    if abs(testbed.dt - config.dt) > 1e-12:
        raise ConfigError(
            f"testbed.dt={config.dt} but the {config.name} testbed steps every {testbed.dt} s; "
            f"set testbed.dt={testbed.dt}"
        )
    layout = testbed.layout
    actual = GripperColumns(layout.gripper, layout.gripper_target, layout.gripper_open, layout.gripper_closed)
    if config.gripper != actual:
        raise ConfigError(
            f"testbed.gripper={config.gripper} does not match the {config.name} testbed's layout; "
            f"set testbed.gripper to {actual}"
        )
    return testbed


def as_testbed(world: Testbed | SimConfig | PickPlaceEnv) -> Testbed:
    """A testbed from what a NumPy-only caller has (its `SimConfig` or env); a testbed unchanged."""
    if isinstance(world, SimConfig):
        return NumpyTestbed(world)
    if isinstance(world, PickPlaceEnv):
        return NumpyTestbed(world.config)
    return world
