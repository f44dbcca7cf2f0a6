"""`make bench`: speed and size figures, reported as medians and ratios.

    python -m study.bench [--outputs outputs/bench] [--repeats 5] [--quick]

Everything runs on one thread (the setting each job uses). Timings on a
shared machine are noisy: read the ratios, and the medians over repeats; the
training figures are CPU seconds (`study/bench/training.py`).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from study.bench.metrics import bench as bench_metrics
from study.bench.training import bench_group, bench_training, grid_estimates
from study.data.defects import PAPER_REGIMES, DefectParams, Plan, RegimeConfig, make_dataset, run_expert
from study.pipeline.config import project_path
from study.sim.env import PickPlaceEnv, SimConfig

SUBTLE = RegimeConfig("subtle", list(PAPER_REGIMES["subtle"]), 0.4)


def median_seconds(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_sim(repeats: int) -> dict[str, float]:
    sim = SimConfig()
    env = PickPlaceEnv(sim)
    steps = {}
    for batch in (1, 400):
        seconds = median_seconds(
            lambda b=batch: run_expert(env, np.random.default_rng(0), Plan.clean(b, sim.horizon)), repeats
        )
        steps[batch] = batch * sim.horizon / seconds
    dataset = median_seconds(lambda: make_dataset(SUBTLE, DefectParams(), sim, 400, 42), repeats)
    return {
        "env_steps_per_s_batch1": steps[1],
        "env_steps_per_s_batch400": steps[400],
        "batch_speedup": steps[400] / steps[1],
        "dataset_400_seconds": dataset,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--outputs", default="outputs/bench")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="skip the 100k-demo metric pool")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    os.environ.setdefault("RERUN_ANALYTICS", "0")
    outputs = Path(project_path(args.outputs))
    outputs.mkdir(parents=True, exist_ok=True)

    report: dict[str, object] = {}
    print("== simulator (target: dataset < 1 s, batch speed-up >= 50x)")
    report["sim"] = bench_sim(args.repeats)
    print(json.dumps(report["sim"], indent=2))
    print("== metrics (target: all seven on 400 demos < 2 s in total)")
    sizes = (400, 1000, 10000) if args.quick else (400, 1000, 10000, 100000)
    table = bench_metrics(sizes)
    print(table.pivot(index="metric", columns="n_demos", values="seconds").round(3).to_string())
    report["metrics_400_total_seconds"] = float(table.loc[table.n_demos == 400, "seconds"].sum())
    print(f"total on 400 demos: {report['metrics_400_total_seconds']:.3f} s")
    print("== matmul peaks and training (target: training >= 0.5 of the best matmul peak)")
    training = bench_training(args.repeats)
    report["peaks"] = training["peaks"]
    report["training"] = training["rows"]
    print(json.dumps(training["peaks"], indent=2))
    rows = pd.DataFrame(training["rows"]).T.rename_axis("precision x stack")
    print(rows.round(3).to_string())
    print(f"best matmul peak {training['best_peak_gflops']:.0f} GFLOP/s (CPU time, one thread)")
    print("== paper-scale group: the 9 conditions of structural/seed=42, recording on (CPU s per job)")
    report["group"] = bench_group(outputs)
    print(json.dumps(report["group"], indent=2))
    print("== paper grid (54 jobs) on 2 cores, before (fp32, one policy per job) and after (stacks of 9)")
    report["grid"] = grid_estimates(training, report["group"])
    print(json.dumps(report["grid"], indent=2))
    (outputs / "bench.json").write_text(json.dumps(report, indent=2))
    print(f"written {outputs / 'bench.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
