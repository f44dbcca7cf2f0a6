"""The cost of each policy class per paper-scale job: the default learner beside `policy=diffusion`.

One structural job per class (metric `none`, recording off), the same pool and seed: CPU seconds of
its training and of its evaluation (the large one, scale.n_eval episodes), and their ratio to the
default learner's. The job's success and release-signature share come along, one seed, as a sanity
read, not a result.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from study.bench.training import bench_spec
from study.pipeline.config import default_choices
from study.pipeline.job import finish_job, prepare_job, train_jobs

GENERATIVE = "diffusion"  # conf/policy/diffusion.yaml


def job_costs(option: str, outputs: Path, seed: int, scale: str = "paper") -> dict[str, float | None]:
    """CPU seconds of one structural job's training and evaluation under `policy=<option>`."""
    overrides = [f"policy={option}", f"scale={scale}", "rerun=off"]
    with tempfile.TemporaryDirectory(dir=outputs) as tmp:
        spec = bench_spec("none", seed, Path(tmp) / "job", outputs / "cache", f"bench-{option}", overrides)
        job = prepare_job(spec)
        start = time.process_time()
        outcome = train_jobs([job])[0]
        trained = time.process_time()
        result = finish_job(job, outcome)
        finished = time.process_time()
    return {
        "train_cpu_s": trained - start,
        "eval_cpu_s": finished - trained,  # the large evaluation, plus writing scores and policy.pt
        "n_eval": float(result.n_eval_large),
        "success_rate_large": result.success_rate_large,
        "release_signature_share": result.release_signature_share,
        "carry_gripper_command": result.carry_gripper_command,
        "release_region_command": result.release_region_command,
    }


def bench_policy_classes(
    outputs: Path, seed: int = 42, scale: str = "paper"
) -> dict[str, dict[str, float | None]]:
    """`job_costs` of the default learner and of the diffusion policy, with the ratios to the default's."""
    default = default_choices()["policy"]
    rows = {option: job_costs(option, outputs, seed, scale) for option in (default, GENERATIVE)}
    base = rows[default]
    for row in rows.values():
        row["train_over_default"] = row["train_cpu_s"] / base["train_cpu_s"]
        row["eval_over_default"] = row["eval_cpu_s"] / base["eval_cpu_s"]
    return rows
