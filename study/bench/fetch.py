"""The Fetch testbed's speed (MuJoCo env steps per CPU second) and what it makes of the paper grid.

The grid's simulation is every pool once per (regime, seed) and every job's evaluation; its training
costs what a NumPy job's does (the learner does not know the testbed), so that figure is an input.
"""

from __future__ import annotations

import time

import numpy as np

from study.data.defects import Plan, run_expert
from study.testbed.fetch import FetchConfig, FetchTestbed
from study.testbed.fetch.env import fetch_env

REGIMES, CONDITIONS, SEEDS = 2, 9, 10  # the paper grid at 10 seeds: 180 jobs, 20 pools
POOL = 400  # demos per pool at scale=paper
EVAL_SIZES = (50, 100, 200, 500)  # candidate evaluation sizes per job (scale.n_eval)
CORES = 2


def steps_per_cpu_second(testbed: FetchTestbed, episodes: int) -> float:
    """Clean expert episodes, all stepped as one batch: env steps per CPU second."""
    plan = Plan.clean(episodes, testbed.horizon, testbed.layout.action_dim)
    started = time.process_time()
    run_expert(testbed, np.random.default_rng(0), plan)
    return episodes * testbed.horizon / (time.process_time() - started)


def bench(job_cpu_s: float, episodes: int = 40) -> dict[str, float]:
    """Construction time, steps per CPU second, and the grid's minutes on 2 cores for each
    evaluation size, with `job_cpu_s` (a NumPy job's CPU seconds) standing for the rest of a job."""
    config = FetchConfig(horizon=60)  # conf/testbed/fetch.yaml's horizon
    fetch_env.cache_clear()
    started = time.perf_counter()
    testbed = FetchTestbed(config)
    construct = time.perf_counter() - started
    rate = steps_per_cpu_second(testbed, episodes)
    jobs, pools = REGIMES * CONDITIONS * SEEDS, REGIMES * SEEDS
    pool_minutes = pools * POOL * testbed.horizon / rate / 60
    report = {
        "construct_seconds": construct,
        "env_steps_per_cpu_s": rate,
        "pool_400_cpu_s": POOL * testbed.horizon / rate,
        "grid_pools_cpu_minutes": pool_minutes,
    }
    for n_eval in EVAL_SIZES:
        eval_minutes = jobs * n_eval * testbed.horizon / rate / 60
        report[f"grid_minutes_2_cores_n_eval_{n_eval}"] = (
            pool_minutes + eval_minutes + jobs * job_cpu_s / 60
        ) / CORES
    return report
