"""What a command tells its user when it fails for a reason the user can fix: one line, exit 1.

A full disk or an unwritable folder (`study.atomic.write_problem`: the path, the free space, the fix)
and a refused config value (`study.checks.ConfigError`, naming the key) end the command with their
line instead of a traceback. Every other error is raised as it was: it is a bug to see in full.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import sys
from collections.abc import Callable, Sequence
from typing import Any, ParamSpec, TypeVar, get_type_hints

from study.atomic import write_problem
from study.checks import ConfigError

P = ParamSpec("P")
R = TypeVar("R")


def one_line_errors(prog: str) -> Callable[[Callable[P, R]], Callable[P, R]]:
    """Decorate a command's `main` (`prog`: how the user typed it, `study.aggregate`)."""

    def decorate(main: Callable[P, R]) -> Callable[P, R]:
        @functools.wraps(main)
        def run(*args: P.args, **kwargs: P.kwargs) -> R:
            try:
                return main(*args, **kwargs)
            except ConfigError as err:
                raise SystemExit(f"{prog}: error: {err}") from err
            except OSError as err:
                line = write_problem(err)
                if line is None:
                    raise
                raise SystemExit(f"{prog}: error: {line}") from err

        return run

    return decorate


def typo_hints(prog: str, schema: type) -> Callable[[Callable[P, R]], Callable[P, R]]:
    """Decorate a Hydra app's `main`: a command-line key the schema lacks, typed without `+`
    (`policy.lrr=1`), ends the command with "did you mean policy.lr?", before Hydra composes and
    advises `+policy.lrr=1`, which would add a key that no code reads."""

    def decorate(main: Callable[P, R]) -> Callable[P, R]:
        @functools.wraps(main)
        def run(*args: P.args, **kwargs: P.kwargs) -> R:
            problem = next(filter(None, (_unknown(arg, schema) for arg in sys.argv[1:])), None)
            if problem is not None:
                raise SystemExit(f"{prog}: error: {problem}")
            return main(*args, **kwargs)

        return run

    return decorate


def _unknown(arg: str, schema: type) -> str | None:
    """What is wrong with `key=value` if its dotted key walks out of the schema's dataclasses."""
    key = arg.partition("=")[0]
    if "=" not in arg or arg.startswith(("-", "+", "~")) or "." not in key or "/" in key or "@" in key:
        return None  # a flag, an addition or deletion, a group choice, or a top-level key Hydra checks
    node: Any = schema
    parts: Sequence[str] = key.split(".")
    for depth, part in enumerate(parts):
        if not dataclasses.is_dataclass(node):
            return None  # a free-form node (a metric's options, a dict): its keys are the YAML's
        hints = get_type_hints(node)
        if part not in hints and depth == 0:
            return None  # `hydra.*`, or a key a user's config adds at the top: Hydra's to judge
        if part not in hints:
            prefix = ".".join(parts[:depth])
            close = difflib.get_close_matches(part, list(hints), n=1)
            hint = f" (did you mean {prefix}.{close[0]}?)" if close and prefix else ""
            return f"unknown config key {key}{hint}; see `--cfg job` for the keys"
        node = hints[part]
    return None
