"""Wall-clock cost of each curation metric's `score` as the pool grows.

The paper's seven score synthetic views (random-walk states (100, 10), Gaussian
actions (100, 7)): their cost depends on the shapes, not on what the demos show,
and generating 10^5 simulated demos would dwarf the timing itself.

The policy-aware metrics score simulated structural pools instead: what they
cost depends on what they learn (Demo-SCORE trains its classifier only if its
rollouts both succeed and fail, which random actions never do). They are timed
at POLICY_AWARE_SIZES only: their cost grows with the pool's steps (training is
capped, but prediction and DemInf's neighbour search visit every step), and the
budget they are held to is 60 s on a 400-demo pool on one core.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from study.data.defects import DefectParams, make_dataset
from study.data.demos import DemoView
from study.metrics import METRICS, POLICY_AWARE_METRICS, EnvHandle, metric_named, with_env
from study.pipeline.config import composed_regime, composed_testbed

STEPS, STATE_DIM, ACTION_DIM = 100, 10, 7
POLICY_AWARE_SIZES = (400, 1000)
POLICY_AWARE_BUDGET_SECONDS = 60.0  # each on a 400-demo pool, one core (docs/decisions.md)


def synthetic_views(n: int, seed: int = 0) -> list[DemoView]:
    """n views drawn in one numpy call per array, then wrapped."""
    rng = np.random.default_rng(seed)
    states = rng.normal(scale=0.01, size=(n, STEPS, STATE_DIM)).cumsum(axis=1)
    actions = rng.normal(size=(n, STEPS, ACTION_DIM))
    return [DemoView(s, a) for s, a in zip(states, actions, strict=True)]


def simulated_views(n: int, seed: int = 0) -> list[DemoView]:
    """The views of a simulated structural pool of n demos."""
    return make_dataset(composed_regime("structural"), DefectParams(), composed_testbed(), n, seed).views()


def _time(name: str, views: Sequence[DemoView]) -> dict[str, float]:
    """Wall-clock and CPU seconds of one `score`, on one thread as in a job. On a shared machine
    the CPU seconds are the cost on one core; the wall clock also counts time spent waiting."""
    metric = with_env(metric_named(name), EnvHandle.for_job(composed_testbed(), 0))
    with threadpool_limits(1):
        wall, cpu = time.perf_counter(), time.process_time()
        metric.score(views)
        return {"seconds": time.perf_counter() - wall, "cpu_seconds": time.process_time() - cpu}


def bench(
    sizes: Sequence[int] = (400, 1000, 10000, 100000), policy_aware_sizes: Sequence[int] = POLICY_AWARE_SIZES
) -> pd.DataFrame:
    """One row (metric, n_demos, seconds, cpu_seconds) per metric and pool size."""
    rows = []
    for n in sizes:
        views = synthetic_views(n)
        for name in METRICS:
            if name not in POLICY_AWARE_METRICS:
                rows.append({"metric": name, "n_demos": n, **_time(name, views)})
    for n in policy_aware_sizes:
        views = simulated_views(n)
        for name in POLICY_AWARE_METRICS:
            rows.append({"metric": name, "n_demos": n, **_time(name, views)})
    return pd.DataFrame(rows)


if __name__ == "__main__":
    print(bench().to_string(index=False))
