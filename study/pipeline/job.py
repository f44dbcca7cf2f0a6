"""One study job, from config values to its saved outputs; no Hydra in here.

build (or load) the pool -> score -> detection AUROC -> curate -> sample N ->
train -> evaluate -> write scores.csv, policy.pt, recording.rrd, result.json.
`result.json` is written last and atomically: it exists only for a job that
finished, so its presence is what "done" means.

The steps come in three parts, `prepare_job` -> `train_jobs` -> `finish_job`, so
that a launcher can train the policies of several prepared jobs that share a
learner in one stacked model (`study.learn.batched`); `run_job` is the three in a
row for one job, and gives the same numbers.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from threadpoolctl import threadpool_limits

from study.atomic import atomic_path, write_text
from study.data.cache import cached_dataset
from study.data.defects import DefectParams, RegimeConfig, make_dataset
from study.data.demos import Dataset, Demo
from study.learn.batched import Outcome, train_policies
from study.learn.curation import (
    CurationConfig,
    keep_top,
    n_kept,
    oracle_scores,
    rank_demos,
    resolve_keep_fraction,
    sample_training,
)
from study.learn.policy import PolicyConfig, TrainResult
from study.learn.precision import resolve_precision
from study.learn.rollouts import eval_episodes, evaluate
from study.metrics import NO_CURATION, ORACLE
from study.metrics.base import Metric, checked_scores
from study.metrics.detection import auroc, per_defect_auroc
from study.pipeline.config import ScaleConfig
from study.pipeline.layout import POLICY, RECORDING, RESULT, SCORES
from study.pipeline.result import CorruptResult, JobResult
from study.progress import progress
from study.recording import RerunConfig
from study.recording.stream import write_recording
from study.sim.env import PickPlaceEnv, SimConfig

log = logging.getLogger(__name__)
CURATION_SEED_TAG = 7_919  # separates the N-sample stream from the data and eval streams


@dataclass
class JobSpec:
    """Everything a job needs, as plain typed values."""

    regime: RegimeConfig
    metric_name: str
    metric: Metric | None  # None for the label-reading `oracle` and for `none`
    seed: int
    sim: SimConfig
    defects: DefectParams
    policy: PolicyConfig
    scale: ScaleConfig
    curation: CurationConfig
    rerun: RerunConfig
    out_dir: Path
    cache_dir: Path
    config_hash: str
    threads: int = 1
    variant: str = ""  # the job folder's variant segment; "" for the defaults
    variant_values: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Reject a pool too small for N before any work is done."""
        n_keep = n_kept(self.keep_fraction, self.scale.pool_size)
        if self.scale.n_train > n_keep:
            raise ValueError(
                f"scale.n_train={self.scale.n_train} is larger than the kept pool ({n_keep} of "
                f"scale.pool_size={self.scale.pool_size} demos at keep fraction {self.keep_fraction:g}); "
                "raise scale.pool_size or curation.keep_fraction, or lower scale.n_train"
            )

    @property
    def keep_fraction(self) -> float:
        if self.metric_name == NO_CURATION:
            return 1.0
        return resolve_keep_fraction(self.curation.keep_fraction, self.regime.contamination)


def dataset_key(spec: JobSpec) -> dict[str, Any]:
    return {
        "regime": asdict(spec.regime),
        "defects": asdict(spec.defects),
        "sim": asdict(spec.sim),
        "pool_size": spec.scale.pool_size,
        "seed": spec.seed,
    }


def load_pool(spec: JobSpec) -> Dataset:
    def build() -> Dataset:
        return make_dataset(spec.regime, spec.defects, spec.sim, spec.scale.pool_size, spec.seed)

    name = f"{spec.regime.name}-seed{spec.seed}"
    return cached_dataset(spec.cache_dir, name, dataset_key(spec), build)


def score_pool(spec: JobSpec, dataset: Dataset) -> np.ndarray:
    """Scores through the metric interface (views only); oracle and none apart."""
    if spec.metric_name == ORACLE:
        return oracle_scores(dataset.ids, dataset.labels)
    if spec.metric is None:
        return np.zeros(len(dataset.ids))
    return checked_scores(spec.metric, dataset.views(), dataset.ids)  # every metric is order-invariant


def curate(spec: JobSpec, dataset: Dataset, scores: np.ndarray, keep_fraction: float) -> pd.DataFrame:
    """The per-demo table: rank, kept, defect (joined by id after scoring), trained."""
    table = keep_top(rank_demos(dataset.ids, scores), keep_fraction)
    table["defect"] = dataset.labels.defects(list(table["demo_id"]))
    kept = list(table.loc[table["kept"], "demo_id"])
    rng = np.random.default_rng(np.random.SeedSequence([spec.seed, CURATION_SEED_TAG]))
    table["trained"] = table["demo_id"].isin(sample_training(kept, spec.scale.n_train, rng))
    return table


@contextmanager
def job_threads(threads: int) -> Iterator[None]:
    """One thread each for torch and BLAS/OpenMP: parallel jobs then never oversubscribe the cores."""
    torch.set_num_threads(threads)
    with threadpool_limits(threads):
        yield


def run_job(spec: JobSpec) -> JobResult:
    """Run one job and write its outputs into `spec.out_dir`; returns what result.json holds."""
    with job_threads(spec.threads):
        job = prepare_job(spec)
        bar = progress(total=spec.policy.steps, desc=f"train {job.name}")
        outcome = train_jobs([job], on_progress=bar.update)[0]
        bar.close()
        if isinstance(outcome, Exception):
            raise outcome
        return finish_job(job, outcome)


@dataclass
class PreparedJob:
    """A job up to its training: the pool, the scores and the curation table."""

    spec: JobSpec
    dataset: Dataset
    scores: np.ndarray
    table: pd.DataFrame  # one row per demo: rank, kept, defect, trained
    score_seconds: float
    prepare_seconds: float

    @property
    def name(self) -> str:
        return f"{self.spec.regime.name}/{self.spec.metric_name}/{self.spec.seed}"

    @property
    def train_ids(self) -> list[str]:
        return sorted(self.table.loc[self.table["trained"], "demo_id"])  # canonical order for training

    def train_demos(self) -> list[Demo]:
        return self.dataset.by_id(self.train_ids)


def prepare_job(spec: JobSpec) -> PreparedJob:
    """Pool, scores and curation: everything before training."""
    started = time.perf_counter()
    dataset = load_pool(spec)
    t0 = time.perf_counter()
    scores = score_pool(spec, dataset)
    score_seconds = time.perf_counter() - t0
    table = curate(spec, dataset, scores, spec.keep_fraction)
    return PreparedJob(spec, dataset, scores, table, score_seconds, time.perf_counter() - started)


def train_jobs(
    jobs: Sequence[PreparedJob], on_progress: Callable[[int], None] | None = None
) -> list[Outcome]:
    """The policies of jobs that share a learner, trained together; each outcome is the one it gets alone."""
    learner = jobs[0].spec.policy
    if any(job.spec.policy != learner for job in jobs):
        raise ValueError("jobs trained together must share one policy config")
    demos = [job.train_demos() for job in jobs]
    return train_policies(demos, learner, [job.spec.seed for job in jobs], on_progress)


def finish_job(job: PreparedJob, trained: TrainResult) -> JobResult:
    """Evaluate the trained policy and write the job's files; result.json last."""
    started = time.perf_counter()
    spec, dataset, scores, table = job.spec, job.dataset, job.scores, job.table
    keep_fraction = spec.keep_fraction
    is_clean = dataset.labels.is_clean(dataset.ids)
    defects = dataset.labels.defects(dataset.ids)
    # AUROC needs both classes; `none` scores nothing, so it has none to report.
    detect = spec.metric_name != NO_CURATION and is_clean.any() and not is_clean.all()
    kept = list(table.loc[table["kept"], "demo_id"])
    train_ids = job.train_ids

    env = PickPlaceEnv(spec.sim)
    t0 = time.perf_counter()
    rollouts = evaluate(env, trained.policy.act, *eval_episodes(env, spec.seed, spec.scale.n_rollouts))
    eval_seconds = time.perf_counter() - t0

    spec.out_dir.mkdir(parents=True, exist_ok=True)
    write_text(spec.out_dir / SCORES, table.to_csv(index=False))
    with atomic_path(spec.out_dir / POLICY) as tmp:
        torch.save(trained.policy.state_dict(), tmp)
    t0 = time.perf_counter()
    if spec.rerun.mode != "off":
        write_recording(
            spec.out_dir / RECORDING,
            job=f"{spec.regime.name}_{spec.metric_name}_seed{spec.seed}",
            sim=spec.sim,
            dataset=dataset,
            table=table,
            losses=trained.losses,
            rollouts=rollouts,
            caps=spec.rerun,
        )
    record_seconds = time.perf_counter() - t0

    defective_trained = int(sum(not dataset.labels[i].is_clean for i in train_ids))
    result = JobResult(
        regime=spec.regime.name,
        metric=spec.metric_name,
        seed=spec.seed,
        scale=spec.scale.name,
        variant=spec.variant,
        variant_values=spec.variant_values,
        config_hash=spec.config_hash,
        auroc=auroc(scores, is_clean) if detect else None,
        auroc_by_defect=per_defect_auroc(scores, defects) if detect else {},
        success_rate=rollouts.success_rate,
        rollout_success=[bool(s) for s in rollouts.success],
        n_train_demos=len(train_ids),
        n_rollouts=spec.scale.n_rollouts,
        n_kept=len(kept),
        pool_size=len(dataset.ids),
        keep_fraction=keep_fraction,
        train_defect_share=defective_trained / len(train_ids),
        kept_defect_share=float(1 - is_clean[np.isin(dataset.ids, kept)].mean()),
        final_loss=float(trained.losses[-50:].mean()),
        train_samples_per_second=trained.samples / trained.seconds,
        score_seconds=job.score_seconds,
        train_seconds=trained.seconds,
        eval_seconds=eval_seconds,
        record_seconds=record_seconds,
        # a policy trained in a group of K is charged 1/K of the group's training time
        total_seconds=job.prepare_seconds + trained.seconds + time.perf_counter() - started,
        precision=resolve_precision(spec.policy.precision),
        train_group_size=trained.group_size,
    )
    result.save(spec.out_dir / RESULT)
    return result


def finished(out_dir: Path, config_hash: str) -> bool:
    """True if `out_dir` holds a complete result of this very config."""
    try:
        result = JobResult.load(out_dir / RESULT)
    except (OSError, CorruptResult):
        return False
    return result.status == "ok" and result.config_hash == config_hash
