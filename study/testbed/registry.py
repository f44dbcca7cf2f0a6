"""The `testbed` config group's schema, the testbed registry, and the one place a testbed is built.

A testbed is a class declared once, `@register_testbed` above it, with its `name` and a
`build(options, physics)` classmethod; `conf/testbed/<name>.yaml` names it by `_target_`, so a
testbed from outside the study is one module and one YAML. Its own options (`testbed.options`)
are checked by its `Options` dataclass when the config is typed, before any work starts; `physics`
is the `sim` group's `SimConfig`, which only the NumPy testbed reads.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, TypeVar

from study.checks import ConfigError, require
from study.registries import add_declared, target_class
from study.sim.env import SimConfig
from study.testbed.episode_end import EpisodeEnd
from study.testbed.interface import Layout, Scene, Testbed
from study.testbed.task import TaskConfig, apply_task

T = TypeVar("T", bound=type)
_REGISTRY: dict[str, type] = {}
_ATTRIBUTES = ("layout", "horizon", "dt", "rest_height", "release_threshold")
_METHODS = ("key", "sample_starts", "sample_noise", "env", "expert", "scene", "pool_files")


def register_testbed(cls: T) -> T:
    """Class decorator: register a testbed under the `name` its class declares."""
    for method in ("build", *_METHODS):
        if not callable(getattr(cls, method, None)):
            raise TypeError(f"{cls.__name__}: a testbed defines {method}() (study.testbed.interface.Testbed)")
    add_declared(_REGISTRY, cls, cls, "testbed")
    return cls


def registered_testbeds() -> tuple[str, ...]:
    """The names of the testbeds imported so far."""
    return tuple(_REGISTRY)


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
    """`conf/testbed/<name>.yaml`: which testbed (its registered class), its options, its demos' ends."""

    __test__ = False  # not a pytest test class, whatever its name
    _target_: str = "study.testbed.numpy_sim.NumpyTestbed"  # the registered class that builds it
    name: str = ""  # the registered name of its class; empty: whatever `_target_` declares
    dt: float = 0.05  # seconds per control step: the sample period of the demos (metrics read a rate)
    options: Any = None  # the testbed's own options, checked by its class's `Options` dataclass
    gripper: GripperColumns = field(default_factory=GripperColumns)
    episode_end: str = "horizon"  # where recorded demos stop: horizon, or success (+ end_margin steps)
    end_margin: int = 5  # steps recorded after the success test first passes (episode_end=success)

    def __post_init__(self) -> None:
        cls = testbed_class(self)
        self.options = typed_options(cls, self.options)
        require(self.dt > 0, "testbed.dt", self.dt, "> 0")
        self.end  # noqa: B018  (its range checks, at composition)

    @property
    def end(self) -> EpisodeEnd:
        """Where this testbed's recorded demos stop."""
        return EpisodeEnd(self.episode_end, self.end_margin)


def testbed_class(config: TestbedConfig) -> type:
    """The registered class `config._target_` names, held to `config.name` (set from it if empty)."""
    cls = target_class("testbed", config._target_, config.name, _REGISTRY, "@study.testbed.register_testbed")
    config.name = cls.name
    return cls


def typed_options(cls: type, options: Any) -> Any:
    """`testbed.options` as the testbed's `Options` dataclass (None for a testbed that has none)."""
    schema = getattr(cls, "Options", None)
    if schema is None or not is_dataclass(schema):
        if options:
            raise ConfigError(f"testbed.options={dict(options)} but the {cls.name} testbed takes no options")
        return None
    if isinstance(options, schema):
        return options
    given = dict(options or {})
    known = {f.name for f in fields(schema)}
    if unknown := sorted(set(given) - known):
        raise ConfigError(
            f"unknown key(s) testbed.options.{', testbed.options.'.join(unknown)}: the {cls.name} testbed "
            f"takes {', '.join(sorted(known))}"
        )
    return schema(**given)


def make_testbed(config: TestbedConfig, physics: SimConfig, task: TaskConfig | None = None) -> Testbed:
    """The world of `config`'s testbed and `task` (its own task if None), probed: it has the interface,
    steps every `config.dt` seconds (the rate the metrics are configured with) and records the
    fingers where `config.gripper` says."""
    testbed = apply_task(task, testbed_class(config).build(config.options, physics))
    _probe(testbed, config.name)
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


def _probe(testbed: Any, name: str) -> None:
    """The interface check of a built testbed: the attributes downstream code reads, of their types."""
    missing = [a for a in _ATTRIBUTES if not hasattr(testbed, a)]
    if missing:
        raise ConfigError(f"the {name} testbed lacks {', '.join(missing)} (study.testbed.interface.Testbed)")
    if not isinstance(testbed.layout, Layout):
        raise ConfigError(f"the {name} testbed's layout is a {type(testbed.layout).__name__}, not a Layout")
    if not (isinstance(testbed.horizon, int) and testbed.horizon >= 2):
        raise ConfigError(f"the {name} testbed's horizon is {testbed.horizon!r}: an int of at least 2 steps")
    if not isinstance(testbed.scene(), Scene):
        raise ConfigError(f"the {name} testbed's scene() returns no Scene")
