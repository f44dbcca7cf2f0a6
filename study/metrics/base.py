"""The one interface every curation metric shares, and the check on its output.

A metric sees a sequence of `DemoView` (states and actions only) and returns
one finite score per view, in the same order, higher = looks like a better
demo. It never sees ids or labels; the caller zips scores back to ids.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from study import checks
from study.data.demos import DemoView


class Metric(Protocol):
    name: str

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        """(n,) float scores, one per view, higher = better demo."""
        ...


class MetricError(ValueError):
    """A metric produced scores that cannot be used."""


def checked_scores(metric: Metric, views: Sequence[DemoView], demo_ids: Sequence[str]) -> np.ndarray:
    """Score `views` and insist on one finite float per demo."""
    if len(views) == 0:
        raise MetricError(f"metric {metric.name!r} was given an empty dataset: nothing to score")
    scores = np.asarray(metric.score(views), dtype=np.float64)
    if scores.shape != (len(views),):
        raise MetricError(
            f"metric {metric.name!r} returned scores of shape {scores.shape}, expected ({len(views)},)"
        )
    bad = np.flatnonzero(~np.isfinite(scores))
    if len(bad):
        raise MetricError(
            f"metric {metric.name!r} returned {scores[bad[0]]} for demo {demo_ids[bad[0]]!r} "
            f"({len(bad)} non-finite scores in all); fix the metric or its parameters"
        )
    return scores


def require(ok: bool, param: str, value: object, allowed: str) -> None:
    """Reject a metric parameter, naming its config key `metric.<param>` and the allowed range."""
    checks.require(ok, f"metric.{param}", value, allowed)


def require_int(param: str, value: object, low: int, high: int | None = None) -> int:
    """`value` as an int if it is integral and in [low, high], else the `require` error."""
    return checks.require_int(f"metric.{param}", value, low, high)
