"""What every registry of the study shares: a class or value named by its import path, checked.

Each axis (testbeds, tasks, injectors, policy classes, dataset formats, metrics) keeps its own
registry and interface; a user's entry is named by where it lives, `<module>:<attribute>` or a
`_target_`'s `module.Class`, and must be the very object its module registered.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from hydra.utils import get_class

from study.checks import ConfigError


def imported(path: str, key: str) -> Any:
    """The object `path` names: `<module>:<attribute>`, or a dotted `module.Class` (a `_target_`)."""
    module, _, attribute = path.partition(":")
    try:
        return getattr(importlib.import_module(module), attribute) if attribute else get_class(path)
    except (ImportError, ValueError, AttributeError) as err:
        raise ConfigError(
            f"{key}={path!r} cannot be imported ({err}); name it as <module>:<attribute> "
            "(or module.Class in a _target_), its module on the Python path"
        ) from None


def registered(path: str, key: str, is_registered: Callable[[Any], bool], how: str) -> Any:
    """The object `path` names, if its module registered it (`how`: the decorator or call to use)."""
    found = imported(path, key)
    if not is_registered(found):
        raise ConfigError(f"{key}={path!r} is not registered: {how}")
    return found


def add_declared(registry: dict[str, Any], cls: type, entry: Any, kind: str, attribute: str = "name") -> str:
    """Put `entry` in `registry` under the name `cls` declares (once per name); returns the name."""
    name = getattr(cls, attribute, None)
    if not isinstance(name, str) or not name:
        raise TypeError(
            f"{cls.__name__}: a {kind} declares its {attribute}: {attribute}: ClassVar[str] = '...'"
        )
    taken = registry.get(name)
    if taken is not None and (taken if isinstance(taken, type) else type(taken)) is not cls:
        owner = taken if isinstance(taken, type) else type(taken)
        raise ValueError(f"{cls.__name__}: {kind} {attribute} {name!r} is taken by {owner.__name__}")
    registry[name] = entry
    return name


def target_class(group: str, target: str, name: str, registry: dict[str, type], decorator: str) -> type:
    """The class a config group's `_target_` names, registered under the `name` the config gives
    (an empty name: whichever the class declares)."""
    cls = registered(
        target,
        f"{group}._target_",
        lambda c: registry.get(getattr(c, "name", None)) is c,
        f"decorate it with {decorator}",
    )
    if name and cls.name != name:
        raise ConfigError(
            f"{group}.name={name!r} but {target} is the {group} {cls.name!r}; "
            f"set {group}.name={cls.name} (conf/{group}/{cls.name}.yaml)"
        )
    return cls
