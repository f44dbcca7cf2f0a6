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
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from study.bench.audit import bench as bench_audit
from study.bench.fetch import bench as bench_fetch
from study.bench.metrics import POLICY_AWARE_BUDGET_SECONDS
from study.bench.metrics import bench as bench_metrics
from study.bench.performance import PAGE, write_page
from study.bench.policy_class import bench_policy_classes
from study.bench.training import bench_group, bench_spec, bench_training, grid_estimates, profile_step
from study.cli import one_line_errors
from study.data.defects import DefectParams, Plan, make_dataset, run_expert
from study.learn import precision
from study.metrics import PAPER_DETECTORS, POLICY_AWARE_METRICS
from study.pipeline.config import composed_regime, composed_testbed, project_path
from study.pipeline.job import run_job
from study.pipeline.layout import RECORDING


def median_seconds(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_sim(repeats: int) -> dict[str, float]:
    testbed = composed_testbed()
    horizon, action_dim = testbed.horizon, testbed.layout.action_dim
    steps = {}
    for batch in (1, 400):
        seconds = median_seconds(
            lambda b=batch: run_expert(testbed, np.random.default_rng(0), Plan.clean(b, horizon, action_dim)),
            repeats,
        )
        steps[batch] = batch * horizon / seconds
    subtle = composed_regime("subtle")
    dataset = median_seconds(lambda: make_dataset(subtle, DefectParams(), testbed, 400, 42), repeats)
    return {
        "env_steps_per_s_batch1": steps[1],
        "env_steps_per_s_batch400": steps[400],
        "batch_speedup": steps[400] / steps[1],
        "dataset_400_seconds": dataset,
    }


def bench_job(outputs: Path, repeats: int) -> dict[str, float]:
    """Paper-scale structural/knn jobs with recording on, default testbed and learner; medians."""
    results, sizes, cpu = [], [], []
    for r in range(repeats):
        with tempfile.TemporaryDirectory(dir=outputs) as tmp:
            spec = bench_spec("knn", 42, Path(tmp) / "job", outputs / "cache", f"bench{r}")
            started = time.process_time()
            results.append(run_job(spec))
            cpu.append(time.process_time() - started)  # on one thread: the job's time on an idle core
            sizes.append((spec.out_dir / RECORDING).stat().st_size / 1e6)

    def med(key: str) -> float:
        return statistics.median(getattr(r, key) for r in results)

    return {
        "job_seconds": med("total_seconds"),
        "job_cpu_seconds": statistics.median(cpu),
        "job_train_plus_eval_seconds": statistics.median(r.train_seconds + r.eval_seconds for r in results),
        "job_eval_seconds": med("eval_seconds"),
        "eval_episodes": float(results[0].n_eval_large),
        "recording_mb": statistics.median(sizes),
        "recording_share_of_job": statistics.median(r.record_seconds / r.total_seconds for r in results),
        "grid_minutes_estimate_2_cores": 54 * med("total_seconds") / 2 / 60,
    }


def run_audit_bench(outputs: Path, n_episodes: int) -> dict[str, object]:
    """Seven audits per format of one simulated dataset, in a scratch folder removed afterwards."""
    with tempfile.TemporaryDirectory(dir=outputs) as tmp:
        table, costs = bench_audit(Path(tmp), n_episodes)
    print(table.pivot(index="metric", columns="format", values="seconds").round(2).to_string())
    totals = table.groupby("format")["seconds"].sum()
    return {
        "n_episodes": n_episodes,
        **{f"{fmt}_all_metrics_seconds": float(v) for fmt, v in totals.items()},
        **{
            f"{fmt}_read_seconds": float(v)
            for fmt, v in table.groupby("format")["read_seconds"].sum().items()
        },
        **costs,
    }


def bench_precision() -> dict[str, object]:
    """This CPU's class, the cached `auto` decision and a fresh probe beside it."""
    decision = precision.decided()
    probe = precision.measure()
    return {
        "cpu": decision["cpu"],
        "cpu_class": decision["cpu_class"],
        "auto": decision["precision"],
        "speedup": decision["speedup"],
        "threshold": precision.BF16_SPEEDUP,
        "probe_now_speedup": probe.speedup,
    }


@one_line_errors("study.bench")
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--outputs", default="outputs/bench")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="skip the 100k-demo metric pool")
    parser.add_argument("--audit-episodes", type=int, default=10_000, help="episodes of the audited dataset")
    parser.add_argument("--page", default=str(PAGE), help="the performance page to update ('' to skip)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    os.environ.setdefault("RERUN_ANALYTICS", "0")
    outputs = Path(project_path(args.outputs))
    outputs.mkdir(parents=True, exist_ok=True)

    command = "python -m study.bench " + " ".join(argv if argv is not None else sys.argv[1:])
    report: dict[str, object] = {"load": round(os.getloadavg()[0], 2), "command": command.strip()}
    print("== precision: this CPU's class and what policy.precision=auto chose (measured once, cached)")
    report["precision"] = bench_precision()
    print(json.dumps(report["precision"], indent=2))
    print("== simulator (target: dataset < 1 s, batch speed-up >= 50x)")
    report["sim"] = bench_sim(args.repeats)
    print(json.dumps(report["sim"], indent=2))
    print(
        "== metrics (targets: the paper's seven on 400 demos < 2 s in total; "
        f"each policy-aware one on 400 demos <= {POLICY_AWARE_BUDGET_SECONDS:g} s)"
    )
    sizes = (400, 1000, 10000) if args.quick else (400, 1000, 10000, 100000)
    table = bench_metrics(sizes)
    print(table.pivot(index="metric", columns="n_demos", values="seconds").round(3).to_string())
    at_400 = table[table.n_demos == 400].set_index("metric")
    report["metrics_400_total_seconds"] = float(at_400.loc[list(PAPER_DETECTORS), "seconds"].sum())
    report["policy_aware_400_seconds"] = {
        k: {"wall": float(at_400.loc[k, "seconds"]), "cpu": float(at_400.loc[k, "cpu_seconds"])}
        for k in POLICY_AWARE_METRICS
    }
    print(f"the paper's seven, total on 400 demos: {report['metrics_400_total_seconds']:.3f} s")
    for name, seconds in report["policy_aware_400_seconds"].items():
        verdict = "ok" if seconds["cpu"] <= POLICY_AWARE_BUDGET_SECONDS else "OVER BUDGET"
        print(f"{name} on 400 demos: {seconds['cpu']:.1f} CPU s, {seconds['wall']:.1f} s wall ({verdict})")
    print("== matmul peaks and training (target: training >= 0.5 of the best matmul peak)")
    training = bench_training(args.repeats)
    report["peaks"] = training["peaks"]
    report["training"] = training["rows"]
    print(json.dumps(training["peaks"], indent=2))
    rows = pd.DataFrame(training["rows"]).T.rename_axis("precision x stack")
    print(rows.round(3).to_string())
    peaks = ", ".join(f"{name} {gflops:.0f}" for name, gflops in training["peak_gflops"].items())
    print(f"best matmul peaks (GFLOP/s, CPU time, one thread): {peaks}; ratio_to_peak: against its own")
    print(
        "matmul_*: the same step's matmuls alone; ceiling_ratio: training's ratio were every other "
        "operation free"
    )
    steps = {name: f"{row['ms_per_policy_step']:.2f} ms" for name, row in training["rows"].items()}
    print(f"auto chose {training['auto']} on this {report['precision']['cpu_class']} CPU; steps: {steps}")
    print(f"== where the {training['auto']} x9 step goes (torch profiler, self CPU time)")
    report["profile"] = profile_step(training["auto"])
    print(json.dumps(report["profile"], indent=2))
    print("== paper-scale job (targets: train + eval <= 15 s, recording < 25 MB and < 10% of the job)")
    report["job"] = bench_job(outputs, max(1, args.repeats // 2))
    print(json.dumps(report["job"], indent=2))
    print("== paper-scale group: the 9 conditions of structural/seed=42, recording on (CPU s per job)")
    report["group"] = bench_group(outputs)
    print(json.dumps(report["group"], indent=2))
    print("== paper grid (54 jobs) on 2 cores, before (fp32, one policy per job) and after (stacks of 9)")
    report["grid"] = grid_estimates(training, report["group"])
    print(json.dumps(report["grid"], indent=2))
    print("== policy classes: CPU s per paper-scale structural job (target: diffusion within 3x the default)")
    report["policy_classes"] = bench_policy_classes(outputs)
    print(json.dumps(report["policy_classes"], indent=2))
    print("== Fetch testbed (MuJoCo): env steps per CPU second, the 10-seed grid on 2 cores per n_eval")
    report["fetch"] = bench_fetch(report["grid"]["job_cpu_s_after"])
    print(json.dumps(report["fetch"], indent=2))
    print(f"== audit (target: {args.audit_episodes} episodes through all seven metrics <= 60 s per format)")
    report["audit"] = run_audit_bench(outputs, args.audit_episodes)
    print(json.dumps(report["audit"], indent=2))
    (outputs / "bench.json").write_text(json.dumps(report, indent=2))
    print(f"written {outputs / 'bench.json'}")
    if args.page:
        print(f"written {write_page(report, Path(args.page))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
