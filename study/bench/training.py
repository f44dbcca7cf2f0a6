"""Training speed against this CPU's matmul peak, and the paper grid's time before and after stacking.

All timings are CPU seconds of this one-threaded process (`time.process_time`), so
other work on a shared machine slows the figures less than it would wall time; the
training rows and the matmul peaks are measured in the same run, and repeated runs
are interleaved so that a busy spell slows every row alike.
"""

from __future__ import annotations

import dataclasses
import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from study.data.defects import DefectParams, make_dataset
from study.learn.batched import train_policies
from study.learn.policy import MLPPolicy, PolicyConfig
from study.learn.precision import DTYPES, auto_precision, stack_matmuls
from study.metrics import PAPER_CONDITIONS
from study.pipeline.config import composed, composed_regime, composed_testbed
from study.pipeline.job import JobSpec, finish_job, prepare_job, train_jobs
from study.pipeline.layout import RECORDING
from study.pipeline.run import build_spec
from study.testbed import Testbed

GRID_JOBS, CORES = 54, 2
BEFORE = ("fp32", 1)  # the training before stacking: fp32, one policy per job
STACK = 9  # the 9 conditions of one (regime, seed)
ROWS = [BEFORE, ("bf16", 1), ("fp32", STACK), ("bf16", STACK)]


def composed_defaults() -> tuple[Testbed, PolicyConfig]:
    """The testbed and learner conf/config.yaml's defaults list composes (what a default job runs)."""
    cfg = composed()
    return composed_testbed(), OmegaConf.to_object(cfg.policy)


def cpu_seconds(fn: Callable[[], object]) -> float:
    start = time.process_time()
    fn()
    return time.process_time() - start


def matmul_peaks(sizes: tuple[int, ...] = (1024, 2048), repeats: int = 5) -> dict[str, float]:
    """Best GFLOP/s of an n x n matmul per dtype and size."""
    dtypes = {"fp32": torch.float32, "bf16": torch.bfloat16}
    peaks = {}
    for name, dtype in dtypes.items():
        for n in sizes:
            a, b = torch.randn(n, n).to(dtype), torch.randn(n, n).to(dtype)
            count = max(1, int(4e9 // n**3))  # ~0.1-0.5 s per repeat
            best = max(
                count / cpu_seconds(lambda a=a, b=b, c=count: [a @ b for _ in range(c)])
                for _ in range(repeats)
            )
            peaks[f"matmul_{name}_{n}_gflops"] = 2 * n**3 * best / 1e9
    return peaks


def policy_net(learner: PolicyConfig) -> MLPPolicy:
    """A policy of `learner` for the study's 11-D observation and 7-D action (history and chunk set
    its in/out sizes): what the FLOP count and the matmul shapes are read from."""
    return MLPPolicy(np.zeros((2, 11)), np.zeros((2, 7)), learner)


def layer_widths(net: MLPPolicy) -> tuple[int, ...]:
    linears = [m for m in net.net if isinstance(m, torch.nn.Linear)]
    return (linears[0].in_features, *(m.out_features for m in linears))


def matmul_ceiling(widths: tuple[int, ...], k: int, batch: int, steps: int, dtype: torch.dtype) -> float:
    """CPU seconds per policy-step of a step's matmuls alone: what training would take were every
    other operation (casts, ReLU, bias, loss, gather, optimiser) free."""
    step = stack_matmuls(widths, k, batch, dtype)
    step()
    return cpu_seconds(lambda: [step() for _ in range(steps)]) / (steps * k)


def clean_sets(k: int, testbed: Testbed, seed: int = 42) -> list:
    """k training sets of 150 demos drawn from one 400-demo pool (as k curation conditions would)."""
    pool = make_dataset(composed_regime("subtle"), DefectParams(), testbed, 400, seed)
    rng = np.random.default_rng(seed)
    return [pool.by_id(sorted(rng.choice(pool.ids, 150, replace=False))) for _ in range(k)]


def bench_training(repeats: int, steps: int = 400) -> dict[str, object]:
    """CPU ms per policy-step of each (precision, stack size), as GFLOP/s and as a share of the best peak.

    The learner is the default one (conf/config.yaml's testbed and policy). Both precisions are timed;
    the one `auto` rejects on this CPU (bf16 converted on AVX2, ~11x slower) trains `steps // 8`."""
    testbed, learner = composed_defaults()
    sets = clean_sets(STACK, testbed)
    chosen = auto_precision()
    net = policy_net(learner)
    widths = layer_widths(net)
    times: dict[tuple[str, int], list[float]] = {row: [] for row in ROWS}
    ceilings: dict[tuple[str, int], list[float]] = {row: [] for row in ROWS}
    peaks: list[dict[str, float]] = []
    for _ in range(repeats):
        peaks.append(matmul_peaks(repeats=2))
        for precision, k in ROWS:
            n = steps if precision == chosen else max(steps // 8, 10)
            config = dataclasses.replace(learner, steps=n, precision=precision)
            seconds = cpu_seconds(lambda c=config, k=k: train_policies(sets[:k], c, list(range(k))))
            times[(precision, k)].append(seconds / (n * k))
            dtype = torch.bfloat16 if precision == "bf16" else torch.float32
            ceilings[(precision, k)].append(matmul_ceiling(widths, k, learner.batch_size, n // 4, dtype))
    peak_values = {key: max(p[key] for p in peaks) for key in peaks[0]}
    # Each precision against its own best matmul peak: a bf16 step is judged by what bf16 can reach.
    best_peak = {
        name: max(v for key, v in peak_values.items() if key.startswith(f"matmul_{name}_")) for name in DTYPES
    }
    flops = 3 * net.flops_per_sample() * learner.batch_size
    table = {}
    before = statistics.median(times[BEFORE])
    for (precision, k), values in times.items():
        step = statistics.median(values)
        matmuls = statistics.median(ceilings[(precision, k)])
        table[f"{precision} x{k}"] = {
            "ms_per_policy_step": 1e3 * step,
            "gflops": flops / step / 1e9,
            "ratio_to_peak": flops / step / 1e9 / best_peak[precision],
            "speedup_vs_before": before / step,
            "matmul_ms_per_policy_step": 1e3 * matmuls,
            "matmul_share_of_step": matmuls / step,
            "ceiling_ratio_to_peak": flops / matmuls / 1e9 / best_peak[precision],
        }
    return {
        "peaks": peak_values,
        "peak_gflops": best_peak,
        "rows": table,
        "seconds_per_step": times,
        "auto": chosen,
    }


def bench_spec(
    name: str, seed: int, out_dir: Path, cache: Path, tag: str, overrides: Sequence[str] = ()
) -> JobSpec:
    """A paper-scale structural job of the default testbed and learner (or `overrides`), built as
    `study.run` builds it (its cache in `cache`, its hash replaced by `tag`: the bench never resumes)."""
    cfg = composed(["regime=structural", f"metric={name}", f"seed={seed}", *overrides])
    return dataclasses.replace(build_spec(cfg, out_dir), cache_dir=cache, config_hash=tag)


def _group_specs(outputs: Path, cache: Path, seed: int) -> list[JobSpec]:
    return [bench_spec(name, seed, outputs / name, cache, f"bench-{name}") for name in PAPER_CONDITIONS]


def bench_group(outputs: Path, seed: int = 42) -> dict[str, float]:
    """One paper-scale group (the 9 conditions of structural/seed), recording on: CPU seconds per job."""
    with tempfile.TemporaryDirectory(dir=outputs) as tmp:
        specs = _group_specs(Path(tmp), outputs / "cache", seed)
        prepare_job(specs[0])  # build the pool into the cache first: a grid builds it once per 9 jobs
        start = time.process_time()
        jobs = [prepare_job(spec) for spec in specs]
        prepared = time.process_time()
        outcomes = train_jobs(jobs)
        trained = time.process_time()
        results = [finish_job(job, outcome) for job, outcome in zip(jobs, outcomes, strict=True)]
        finished = time.process_time()
        recording_mb = statistics.median((s.out_dir / RECORDING).stat().st_size / 1e6 for s in specs)
    n = len(specs)
    prepare, train, finish = prepared - start, trained - prepared, finished - trained
    job = (prepare + train + finish) / n
    return {
        "jobs": n,
        "prepare_cpu_s_per_job": prepare / n,
        "train_cpu_s_per_job": train / n,
        "finish_cpu_s_per_job": finish / n,
        "other_cpu_s_per_job": (prepare + finish) / n,
        "job_cpu_s": job,
        "recording_mb": recording_mb,
        "recording_share_of_job": statistics.median(r.record_seconds for r in results) / job,
    }


def grid_minutes(seconds_per_job: float) -> float:
    """The paper grid on 2 cores, jobs spread evenly (start-up and the pools' first build left out)."""
    return GRID_JOBS * seconds_per_job / CORES / 60


def grid_estimates(
    training: dict[str, object], group: dict[str, float], steps: int = 3000
) -> dict[str, float]:
    """Before: every job trains alone in fp32; after: stacks of 9 at the precision `auto` chose here."""
    per_step = training["seconds_per_step"]
    after_key = (training["auto"], STACK)
    before_job = group["other_cpu_s_per_job"] + steps * statistics.median(per_step[BEFORE])
    after_job = group["job_cpu_s"]
    return {
        "job_cpu_s_before": before_job,
        "job_cpu_s_after": after_job,
        "after_stack": f"{after_key[0]} x{after_key[1]}",
        "grid_minutes_2_cores_before": grid_minutes(before_job),
        "grid_minutes_2_cores_after": grid_minutes(after_job),
        "grid_after_over_before": after_job / before_job,
    }


def profile_step(precision: str, k: int = STACK, steps: int = 100, top: int = 8) -> dict[str, float]:
    """Where a stacked step's CPU time goes: the `top` ops by self CPU time, as shares of the whole
    (the torch profiler over `steps` steps of the default learner; the rest summed as `other`)."""
    testbed, learner = composed_defaults()
    sets = clean_sets(k, testbed)
    config = dataclasses.replace(learner, steps=steps, precision=precision)
    train_policies(sets, dataclasses.replace(config, steps=5), list(range(k)))  # warm-up
    with torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU]) as prof:
        train_policies(sets, config, list(range(k)))
    ops = sorted(prof.key_averages(), key=lambda e: e.self_cpu_time_total, reverse=True)
    total = sum(e.self_cpu_time_total for e in ops)
    shares = {e.key: e.self_cpu_time_total / total for e in ops[:top]}
    return shares | {"other": 1.0 - sum(shares.values())}
