"""What a command tells its user when it fails for a reason the user can fix: one line, exit 1.

A full disk or an unwritable folder (`study.atomic.write_problem`: the path, the free space, the fix)
and a refused config value (`study.checks.ConfigError`, naming the key) end the command with their
line instead of a traceback. Every other error is raised as it was: it is a bug to see in full.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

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
