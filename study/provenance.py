"""Hashes that key cached pools and finished jobs: of config values, and of the code behind them.

The code hash follows imports, not a hand-kept file list: it covers a module's
source and, recursively, the source of every `study` module it refers to, so a
new helper that a metric starts to use is covered the day it is imported. Code a
config builds by name (`_target_: study.metrics.knn.KNN`) is never imported by the
job's own modules, so `target_modules` finds it in the config values.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import inspect
import json
import sys
from collections.abc import Iterator, Mapping
from types import ModuleType
from typing import Any

PACKAGE = "study"


def config_hash(values: Mapping[str, Any]) -> str:
    text = json.dumps(values, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _home(obj: object) -> ModuleType | None:
    """The `study` module an object of a namespace comes from, if any."""
    name = obj.__name__ if inspect.ismodule(obj) else getattr(obj, "__module__", None)
    if not isinstance(name, str) or not (name == PACKAGE or name.startswith(PACKAGE + ".")):
        return None
    return sys.modules.get(name)


def imported_closure(root: str, exclude: tuple[str, ...] = ()) -> list[ModuleType]:
    """`root` and every `study` module reachable through the names it and they import, sorted."""
    seen: dict[str, ModuleType] = {}
    stack = [sys.modules[root]]
    while stack:
        module = stack.pop()
        if module.__name__ in seen or module.__name__.startswith(exclude):
            continue
        seen[module.__name__] = module
        stack.extend(m for obj in vars(module).values() if (m := _home(obj)) is not None)
    return [seen[name] for name in sorted(seen)]


@functools.cache
def code_digest(root: str, exclude: tuple[str, ...] = ()) -> str:
    """Hash of the source of `root`'s import closure within `study` (see `imported_closure`)."""
    __import__(root)
    h = hashlib.sha256()
    for module in imported_closure(root, exclude):
        h.update(module.__name__.encode() + _source(module).encode())
    return h.hexdigest()[:16]


def _source(module: ModuleType) -> str:
    """A module's source; a compiled one (no source to read) counts by its name and version."""
    try:
        return inspect.getsource(module)
    except (OSError, TypeError):
        return f"{module.__name__} {getattr(module, '__version__', '')}"


def _targets(values: Any) -> Iterator[str]:
    """Every `_target_` string anywhere in nested config values."""
    if isinstance(values, Mapping):
        for key, value in values.items():
            if key == "_target_" and isinstance(value, str):
                yield value
            else:
                yield from _targets(value)
    elif isinstance(values, list | tuple):
        for value in values:
            yield from _targets(value)


@functools.cache
def target_module(target: str) -> str:
    """The module a `_target_` lives in: its longest prefix that imports ('a.b.Class.method' -> 'a.b')."""
    parts = target.split(".")
    for end in range(len(parts), 0, -1):
        name = ".".join(parts[:end])
        try:
            importlib.import_module(name)
        except ImportError:
            continue
        return name
    raise ImportError(f"_target_ {target!r}: no module of it imports; check the path in the config")


def target_modules(values: Mapping[str, Any]) -> list[str]:
    """The modules of every `_target_` in resolved config values, sorted and without repeats."""
    return sorted({target_module(t) for t in _targets(values)})
