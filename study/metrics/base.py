"""The one interface every curation metric shares, and the check on its output.

A metric sees a sequence of `DemoView` (states and actions only) and returns
one finite score per view, in the same order, higher = looks like a better
demo. It never sees ids or labels; the caller zips scores back to ids.

A metric that compares demos with each other needs a pool of some size: it declares
`check_pool_size(pool_size)` (raising through `require_pool`), which the job calls with
the config, before any pool is built.

A metric that rolls a policy out in the simulator (Demo-SCORE) declares
`needs_env = True` and is handed an `EnvHandle` by the job through `with_env`:
the simulator's physics and a seed for its own episodes, nothing else. The
handle holds no pool, regime, defect parameter or label, so the label wall
stands for these metrics as for every other.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from study import checks
from study.data.demos import DemoView
from study.testbed import BatchEnv, Layout, Testbed


class Metric(Protocol):
    name: str

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        """(n,) float scores, one per view, higher = better demo."""
        ...


class MetricError(ValueError):
    """A metric produced scores that cannot be used."""


# A tag mixed into the job seed: the handle's episodes share no random stream with the
# demos (SeedSequence(seed).spawn) or with the job's evaluation episodes (rollouts.py).
ENV_SEED_TAG = 314_159


@dataclass(frozen=True)
class EnvHandle:
    """The simulator a metric may roll out in: the job's testbed and a seed for its episodes.

    Deliberately nothing about the pool: no regime, no defect parameters, no labels.
    """

    testbed: Testbed
    seed: int

    @classmethod
    def for_job(cls, testbed: Testbed, job_seed: int) -> EnvHandle:
        """The handle of a job: its testbed and an episode seed derived from (not equal to) its seed."""
        seed = int(np.random.SeedSequence([job_seed, ENV_SEED_TAG]).generate_state(1)[0])
        return cls(testbed, seed)

    def make(self) -> BatchEnv:
        return self.testbed.env()

    def rng(self, *stream: int) -> np.random.Generator:
        """A generator for one named stream of the metric's episodes (e.g. initial states)."""
        return np.random.default_rng(np.random.SeedSequence([self.seed, *stream]))


def with_env(metric: Metric, env: EnvHandle) -> Metric:
    """`metric` given the simulator if it declares `needs_env`; any other metric unchanged."""
    if not getattr(metric, "needs_env", False):
        return metric
    return metric.with_env(env)  # type: ignore[attr-defined]


def checked_scores(metric: Metric, views: Sequence[DemoView], demo_ids: Sequence[str]) -> np.ndarray:
    """Score `views` and insist on one finite float per demo."""
    if len(views) == 0:
        raise MetricError(f"metric {metric.name!r} was given an empty dataset: nothing to score")
    return checked(metric.name, metric.score(views), demo_ids)


def checked(name: str, scores: object, demo_ids: Sequence[str]) -> np.ndarray:
    """`scores` as float64, if they are one finite float per demo of `demo_ids`; else the error."""
    scores = np.asarray(scores, dtype=np.float64)
    if scores.shape != (len(demo_ids),):
        shape, expected = scores.shape, (len(demo_ids),)
        raise MetricError(f"metric {name!r} returned scores of shape {shape}, expected {expected}")
    bad = np.flatnonzero(~np.isfinite(scores))
    if len(bad):
        raise MetricError(
            f"metric {name!r} returned {scores[bad[0]]} for demo {demo_ids[bad[0]]!r} "
            f"({len(bad)} non-finite scores in all); fix the metric or its parameters"
        )
    return scores


def require_pool(pool_size: int, need: int, who: str, fix: str = "raise scale.pool_size") -> None:
    """Reject a pool of `pool_size` demos where `who` (a metric, the option that sets `need`) needs `need`."""
    if pool_size < need:
        raise checks.ConfigError(
            f"scale.pool_size={pool_size} is too small for {who}: it needs at least {need} demos; {fix}"
        )


def check_pool_size(metric: Metric, pool_size: int) -> None:
    """Reject, before any work, a pool too small for `metric`, if it declares `check_pool_size`."""
    check = getattr(metric, "check_pool_size", None)
    if callable(check):
        check(pool_size)


# A metric's column options and the width of the arrays they index (a state's, an action's).
COLUMN_OPTIONS = {"ee_columns": "state_dim", "action_columns": "action_dim"}


def check_columns(metric: Metric, layout: Layout, testbed: str) -> None:
    """Reject, before any pool is built, a column option beyond the testbed's state or action."""
    for option, width_of in COLUMN_OPTIONS.items():
        columns, width = getattr(metric, option, None), getattr(layout, width_of)
        bad = [c for c in columns or () if not (isinstance(c, int) and 0 <= c < width)]
        if bad:
            what = width_of.split("_")[0]
            raise checks.ConfigError(
                f"metric.{option}={list(columns)} names column(s) {bad} that the {testbed} testbed's {what} "
                f"lacks: it has {width} columns, so choose among 0..{width - 1}"
            )


def require(ok: bool, param: str, value: object, allowed: str) -> None:
    """Reject a metric parameter, naming its config key `metric.<param>` and the allowed range."""
    checks.require(ok, f"metric.{param}", value, allowed)


def require_int(param: str, value: object, low: int, high: int | None = None) -> int:
    """`value` as an int if it is integral and in [low, high], else the `require` error."""
    return checks.require_int(f"metric.{param}", value, low, high)


def require_columns(param: str, value: Sequence[int] | None) -> tuple[int, ...] | None:
    """A column subset as a tuple of distinct indices >= 0, or None (every column)."""
    if value is None:
        return None
    cols = tuple(value)
    ok = len(cols) >= 1 and len(set(cols)) == len(cols) and all(checks.is_index(c) for c in cols)
    require(ok, param, list(cols), "null (every column) or a non-empty list of distinct indices >= 0")
    return tuple(int(c) for c in cols)
