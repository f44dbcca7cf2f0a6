"""Hashes that key cached pools and finished jobs: of config values, and of the code behind them.

The code hash follows imports, not a hand-kept file list: it covers a module's
source and, recursively, the source of every `study` module it refers to, and of
every module of its own top-level package (a user's metric package and its
helpers); installed third-party distributions count by name and version, so a
new helper that a metric starts to use is covered the day it is imported. Code a
config builds by name (`_target_: study.metrics.knn.KNN`) is never imported by the
job's own modules, so `target_modules` finds it in the config values.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.metadata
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


def _top(name: str) -> str:
    return name.partition(".")[0]


def _module_of(obj: object) -> str | None:
    name = obj.__name__ if inspect.ismodule(obj) else getattr(obj, "__module__", None)
    return name if isinstance(name, str) else None


def _home(obj: object, packages: frozenset[str]) -> ModuleType | None:
    """The module of `packages` an object of a namespace comes from, if any."""
    name = _module_of(obj)
    return sys.modules.get(name) if name is not None and _top(name) in packages else None


def installed_distribution(top: str) -> str | None:
    """'name==version' of the installed third-party distribution a top-level package comes from, or None
    for the study, a user's package on the path or installed editable (counted by source), and the
    standard library. A module under site-packages changes only with its distribution's version."""
    module = sys.modules.get(top)
    where = str(getattr(module, "__file__", None) or "")
    if top == PACKAGE or not any(part in where for part in ("site-packages", "dist-packages")):
        return None
    names = importlib.metadata.packages_distributions().get(top)
    if not names:
        return None
    return f"{names[0]}=={importlib.metadata.version(names[0])}"


def imported_closure(root: str, exclude: tuple[str, ...] = ()) -> list[ModuleType]:
    """`root` and every module reachable through the names it and they import within `study` and the
    root's own top-level package (a user's metric and the helpers of its package), sorted."""
    packages = frozenset({PACKAGE, _top(root)})
    seen: dict[str, ModuleType] = {}
    stack = [sys.modules[root]]
    while stack:
        module = stack.pop()
        if module.__name__ in seen or module.__name__.startswith(exclude):
            continue
        seen[module.__name__] = module
        stack.extend(m for obj in vars(module).values() if (m := _home(obj, packages)) is not None)
    return [seen[name] for name in sorted(seen)]


def _distributions(modules: list[ModuleType]) -> list[str]:
    """The third-party distributions a user's modules use, by name and version (not the study's own:
    its dependencies are pinned by its lock file, and adding them would re-key every finished job)."""
    found = set()
    for module in modules:
        if _top(module.__name__) == PACKAGE:
            continue
        for obj in vars(module).values():
            name = _module_of(obj)
            if name is not None and _top(name) not in (PACKAGE, _top(module.__name__)):
                found.add(installed_distribution(_top(name)))
    return sorted(d for d in found if d is not None)


@functools.cache
def code_digest(root: str, exclude: tuple[str, ...] = ()) -> str:
    """Hash of the source of `root`'s import closure (see `imported_closure`); a root in an installed
    third-party distribution (a `_target_` of scikit-learn's) counts by that distribution's version."""
    __import__(root)
    h = hashlib.sha256()
    distribution = installed_distribution(_top(root))
    if distribution is not None:
        h.update(distribution.encode())
        return h.hexdigest()[:16]
    modules = imported_closure(root, exclude)
    for module in modules:
        h.update(module.__name__.encode() + _source(module).encode())
    for used in _distributions(modules):
        h.update(used.encode())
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
