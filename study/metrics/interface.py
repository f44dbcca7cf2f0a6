"""The metric interface as checkable rules, run on a small probe before a job does any work.

A study metric is tested against these rules in the test suite; a metric from a user's own
package (`hydra.searchpath=[pkg://their_pkg.conf]`) is checked here instead, on a probe of a
few demos, so that a class that breaks the interface stops the job before the pool is built,
scored or trained on, with a message naming the rule it breaks.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from study.data.demos import DemoView
from study.metrics.base import Metric, MetricError

RULES: dict[str, str] = {
    "name": "a metric has a `name`, a non-empty string: the one its YAML gives (`name: <metric>`)",
    "unique name": "a metric from outside the study takes a name that none of the study's metrics has",
    "score method": "a metric has a method `score(views)`",
    "one score per demo": "`score(views)` returns one float per view: an array of shape (len(views),)",
    "finite": "every score is a finite float (no NaN, no inf)",
    "deterministic": "scoring the same views twice gives the same scores (seed any random draw)",
    "order-invariant": "a demo's score does not depend on its position: permuted views, permuted scores",
}
PROBE_SIZE = 24  # demos in the probe: enough for a metric that compares demos with each other
# Scores of permuted views may differ by floating-point summation order, never by more.
RTOL, ATOL = 1e-6, 1e-9


class InterfaceError(MetricError):
    """A metric breaks one rule of the interface; `rule` is its key in `RULES`."""

    def __init__(self, metric: str, rule: str, detail: str) -> None:
        self.rule = rule
        super().__init__(f"metric {metric!r} breaks the interface rule '{rule}' ({RULES[rule]}): {detail}")


def check_declaration(metric: object, name: str, taken: Sequence[str] = ()) -> None:
    """The rules a class shows without scoring: `name` (equal to the YAML's, not in `taken`) and `score`."""
    own = getattr(metric, "name", None)
    if not isinstance(own, str) or not own:
        raise InterfaceError(name, "name", f"{type(metric).__name__}.name is {own!r}")
    if own != name:
        raise InterfaceError(
            name, "name", f"{type(metric).__name__}.name is {own!r}, its YAML says name: {name}"
        )
    if name in taken:
        raise InterfaceError(
            name, "unique name", f"{name!r} is the study's own metric; name yours something else"
        )
    if not callable(getattr(metric, "score", None)):
        raise InterfaceError(name, "score method", f"{type(metric).__name__} has no callable `score`")


def _scores(metric: Metric, views: Sequence[DemoView]) -> np.ndarray:
    """`metric.score(views)` as a float array, or the rule its output breaks."""
    try:
        out = metric.score(views)
    except Exception as err:
        raise MetricError(
            f"metric {metric.name!r} raised on the interface probe ({len(views)} demos): "
            f"{type(err).__name__}: {err}"
        ) from err
    try:
        scores = np.asarray(out, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InterfaceError(
            metric.name, "one score per demo", f"it returned {type(out).__name__}, not numbers"
        ) from err
    if scores.shape != (len(views),):
        raise InterfaceError(
            metric.name,
            "one score per demo",
            f"it returned shape {scores.shape} for {len(views)} views, expected ({len(views)},)",
        )
    bad = np.flatnonzero(~np.isfinite(scores))
    if len(bad):
        raise InterfaceError(
            metric.name,
            "finite",
            f"the demo at position {bad[0]} scored {float(scores[bad[0]])} "
            f"({len(bad)} of {len(views)} non-finite)",
        )
    return scores


def _first_mismatch(a: np.ndarray, b: np.ndarray) -> int | None:
    close = np.isclose(a, b, rtol=RTOL, atol=ATOL * max(1.0, float(np.abs(a).max())))
    return None if close.all() else int(np.flatnonzero(~close)[0])


def check_behaviour(metric: Metric, views: Sequence[DemoView], seed: int) -> None:
    """Score `views` three times (as given, again, permuted) and insist on the scoring rules."""
    if len(views) < 2:
        raise ValueError(f"the interface probe needs at least 2 demos, got {len(views)}")
    first = _scores(metric, views)
    again = _scores(metric, views)
    if (i := _first_mismatch(first, again)) is not None:
        raise InterfaceError(
            metric.name,
            "deterministic",
            f"the demo at position {i} scored {float(first[i])!r}, then {float(again[i])!r}",
        )
    order = _derangement(len(views), seed)
    permuted = _scores(metric, [views[j] for j in order])
    if (i := _first_mismatch(first[order], permuted)) is not None:
        raise InterfaceError(
            metric.name,
            "order-invariant",
            f"a demo scored {float(first[order[i]])!r} at position {order[i]} and {float(permuted[i])!r} at "
            f"position {i}; score each demo by its own states and actions (or compare it with the "
            "pool as a set)",
        )


def _derangement(n: int, seed: int) -> np.ndarray:
    """A seeded permutation that moves every position, so a position-dependent score always shows."""
    cycle = np.random.default_rng(np.random.SeedSequence([seed, n])).permutation(n)
    order = np.empty(n, dtype=np.intp)
    order[cycle] = np.roll(cycle, -1)  # one n-cycle through a random order: no fixed point
    return order
