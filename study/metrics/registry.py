"""The metric registry: a study metric declares itself once, on its class; every name list reads it.

A metric's class holds its name (the default of its `name` field, which its YAML repeats as
`name: <metric>` and the job folder takes), its display `label` and its `family`.
`@register_metric(order=..., paper=...)` above its `@dataclass` adds where it stands in the
tables and whether the paper's tables are about it, and holds every instance to the
registered name, so a YAML or override that names the class otherwise fails when it is built.

    @register_metric(order=6, paper=True)
    @dataclass
    class KNN:
        name: str = "knn"
        label: ClassVar[str] = "kNN"
        family: ClassVar[str] = "state-aware"
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

# structural-aware: a score of the task's structure (when the gripper lets go), not of motion statistics.
FAMILIES: tuple[str, ...] = ("action-only", "state-aware", "policy-aware", "structural-aware")

T = TypeVar("T", bound=type)


@dataclass(frozen=True)
class Registered:
    """One registered metric: its class and what the tables need to know of it."""

    name: str
    cls: type
    order: int  # its place in the tables: the paper's seven in its order, then the rest
    paper: bool  # one of the seven detectors the paper's tables and claims are about


_REGISTRY: dict[str, Registered] = {}


def register_metric(*, order: int, paper: bool = False) -> Callable[[T], T]:
    """Class decorator (above `@dataclass`): register the metric under the name its class declares."""

    def register(cls: T) -> T:
        name = _declared_name(cls)
        _check_new(cls, name, order)
        _hold_to_name(cls, name)
        _REGISTRY[name] = Registered(name, cls, order, paper)
        return cls

    return register


def registered() -> tuple[Registered, ...]:
    """Every registered metric, in table order."""
    return tuple(sorted(_REGISTRY.values(), key=lambda entry: entry.order))


def _declared_name(cls: type) -> str:
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name:
        raise TypeError(f"{cls.__name__}: a metric declares its name as a field default: name: str = '...'")
    return name


def _check_new(cls: type, name: str, order: int) -> None:
    """Names and places are unique; family and label are declared and the family is known."""
    if name in _REGISTRY:
        raise ValueError(f"{cls.__name__}: metric name {name!r} is taken by {_REGISTRY[name].cls.__name__}")
    taken = {entry.order: entry.name for entry in _REGISTRY.values()}
    if order in taken:
        raise ValueError(f"{cls.__name__}: order={order} is taken by metric {taken[order]!r}")
    if getattr(cls, "family", None) not in FAMILIES:
        raise ValueError(f"{cls.__name__}.family must be one of {', '.join(FAMILIES)}")
    if not isinstance(getattr(cls, "label", None), str):
        raise TypeError(f"{cls.__name__}: a metric declares its display label, `label: ClassVar[str]`")


def _hold_to_name(cls: type, name: str) -> None:
    """Wrap `__init__` so an instance built under another name (its YAML's `name:`) fails, naming the fix."""
    init = cls.__init__

    @functools.wraps(init)
    def checked_init(self: Any, *args: Any, **kwargs: Any) -> None:
        init(self, *args, **kwargs)
        if type(self) is cls and self.name != name:  # a subclass is a metric of its own
            raise ValueError(
                f"metric.name={self.name!r} is out of range: {cls.__name__} is the study's metric {name!r}; "
                f"its YAML (conf/metric/{name}.yaml) says name: {name}, and a metric of your own takes "
                "a class of its own"
            )

    cls.__init__ = checked_init  # type: ignore[misc]
