"""Wall-clock cost of each curation metric's `score` as the pool grows.

Views are synthetic (random-walk states (100, 10), Gaussian actions (100, 7)):
the cost of a metric depends on the shapes, not on what the demos show, and
generating 10^5 simulated demos would dwarf the timing itself.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import pandas as pd

from study.data.demos import DemoView
from study.metrics import METRICS, build_metric

STEPS, STATE_DIM, ACTION_DIM = 100, 10, 7


def synthetic_views(n: int, seed: int = 0) -> list[DemoView]:
    """n views drawn in one numpy call per array, then wrapped."""
    rng = np.random.default_rng(seed)
    states = rng.normal(scale=0.01, size=(n, STEPS, STATE_DIM)).cumsum(axis=1)
    actions = rng.normal(size=(n, STEPS, ACTION_DIM))
    return [DemoView(s, a) for s, a in zip(states, actions, strict=True)]


def bench(sizes: Sequence[int] = (400, 1000, 10000, 100000)) -> pd.DataFrame:
    """One row (metric, n_demos, seconds) per metric and pool size."""
    rows = []
    for n in sizes:
        views = synthetic_views(n)
        for name in METRICS:
            metric = build_metric(name)
            start = time.perf_counter()
            metric.score(views)
            rows.append({"metric": name, "n_demos": n, "seconds": time.perf_counter() - start})
    return pd.DataFrame(rows)


if __name__ == "__main__":
    print(bench().to_string(index=False))
