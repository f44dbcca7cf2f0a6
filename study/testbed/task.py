"""The `task` config group: what a testbed's world is asked to do, one registered class per task.

A testbed owns its simulator, layout, observation and scene; a task owns what is asked in that
world: where the block and goal are placed, the scripted expert that does it (with its phase
schedule), and the success test. A task is a class declared once with `@register_task` and its
`name`, named by `conf/task/<name>.yaml`'s `_target_`, whose `build(testbed, options)` returns the
world the task runs in: the testbed itself for today's one task (`pick_place`), or a testbed whose
placement, expert or success test are the task's. One name serves every testbed the task is
defined on; a task refuses, naming the fix, a testbed it is not defined on. A task other than the
default one must show in the testbed's `key()`, so its pools are cached apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

from study.checks import ConfigError
from study.registries import add_declared, target_class
from study.testbed.interface import Testbed

T = TypeVar("T", bound=type)
_REGISTRY: dict[str, type] = {}


def register_task(cls: T) -> T:
    """Class decorator: register a task under the `name` its class declares."""
    if not callable(getattr(cls, "build", None)):
        raise TypeError(f"{cls.__name__}: a task defines build(testbed, options) -> Testbed")
    add_declared(_REGISTRY, cls, cls, "task")
    return cls


@dataclass
class TaskConfig:
    """`conf/task/<name>.yaml`: the registered task class, its name and its own options."""

    __test__ = False  # not a pytest test class
    _target_: str = "study.testbed.task.PickPlace"
    name: str = "pick_place"
    options: Any = None  # the task's own options, read by its class

    def __post_init__(self) -> None:
        task_class(self)


def task_class(config: TaskConfig) -> type:
    """The registered class `config._target_` names, held to `config.name`."""
    return target_class("task", config._target_, config.name, _REGISTRY, "@study.testbed.register_task")


def apply_task(config: TaskConfig | None, testbed: Testbed) -> Testbed:
    """The world `config`'s task runs in on `testbed` (the testbed itself for no task)."""
    if config is None:
        return testbed
    return task_class(config)().build(testbed, config.options)


@register_task
class PickPlace:
    """Pick the block up and place it in the goal: each testbed's own placement, expert and success."""

    name: ClassVar[str] = "pick_place"

    def build(self, testbed: Testbed, options: Any) -> Testbed:
        if options:
            raise ConfigError(f"task.options={dict(options)}: the pick_place task takes no options")
        return testbed
