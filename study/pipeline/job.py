"""One study job, from config values to its saved outputs; no Hydra in here.

build (or load) the pool -> score -> detection AUROC -> curate -> sample N ->
train -> evaluate (the large set in one batch; its first n_rollouts episodes are the
protocol's) -> write scores.csv, policy.pt, recording.rrd, result.json.
`result.json` is written last and atomically: it exists only for a job that
finished, so its presence is what "done" means.

The steps come in three parts, `prepare_job` -> `train_jobs` -> `finish_job`, so
that a launcher can train the policies of several prepared jobs that share a
learner in one stacked model (`study.learn.batched`); `run_job` is the three in a
row for one job, and gives the same numbers. A `stage=detect` job has nothing to
train: `train_jobs` passes it by and `finish_job` writes its scores and result.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from threadpoolctl import threadpool_limits

from study.atomic import atomic_path, write_text
from study.checks import ConfigError
from study.data.defects import DefectParams, RegimeConfig
from study.data.demos import Dataset
from study.data.examples import write_examples
from study.evaluate import EvalConfig, controller, eval_episodes, evaluate, mechanism_fields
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
from study.learn.policy import PolicyConfig
from study.learn.precision import resolve_precision
from study.learn.train import TrainResult
from study.metrics import NO_CURATION, ORACLE
from study.metrics.base import EnvHandle, Metric, check_columns, check_pool_size, with_env
from study.metrics.detection import auroc, per_defect_auroc
from study.metrics.reference import with_reference
from study.pipeline.config import DETECT, FULL, ScaleConfig
from study.pipeline.detection import DetectionConfig, length_fields, shown_pool
from study.pipeline.layout import EXAMPLES, POLICY, RECORDING, RESULT, SCORES
from study.pipeline.pools import cached_pool, clean_set, pool_key
from study.pipeline.result import CorruptResult, JobResult
from study.pipeline.scoring import Scored, scored
from study.progress import progress
from study.recording import RerunConfig
from study.recording.stream import write_recording
from study.testbed import SimConfig, TaskConfig, Testbed, TestbedConfig, make_testbed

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
    stage: str = FULL  # "detect" stops after scoring: detection sweeps need no policy
    variant: str = ""  # the job folder's variant segment; "" for the defaults
    variant_values: dict[str, str] = field(default_factory=dict)
    reading: str = "ours"  # the conf/reading option: whose reading of the paper's open choices
    evaluation: EvalConfig = field(default_factory=EvalConfig)  # where the evaluation episodes come from
    testbed: TestbedConfig = field(default_factory=TestbedConfig)  # which world; `sim` is the NumPy one's
    task: TaskConfig = field(default_factory=TaskConfig)  # what is asked in it
    detection: DetectionConfig = field(default_factory=DetectionConfig)  # what the metric sees of lengths

    def __post_init__(self) -> None:
        """Reject a pool too small for its metric or for N before any work is done."""
        if self.metric is not None:
            check_pool_size(self.metric, self.scale.pool_size)
        n_keep = n_kept(self.keep_fraction, self.scale.pool_size)
        if self.scale.n_train > n_keep:
            raise ValueError(
                f"scale.n_train={self.scale.n_train} is larger than the kept pool ({n_keep} of "
                f"scale.pool_size={self.scale.pool_size} demos at keep fraction {self.keep_fraction:g}); "
                "raise scale.pool_size or curation.keep_fraction, or lower scale.n_train"
            )
        testbed = self.make_testbed()
        if self.metric is not None:
            check_columns(self.metric, testbed.layout, testbed.name)
        window = self.detection.window
        if isinstance(window, int) and window > (horizon := testbed.horizon):
            raise ConfigError(
                f"detection.truncate_t={window} is longer than every demo ({horizon}-step episodes): "
                f"choose at most {horizon}"
            )

    def make_testbed(self) -> Testbed:
        return make_testbed(self.testbed, self.sim, self.task)

    @property
    def keep_fraction(self) -> float:
        if self.metric_name == NO_CURATION:
            return 1.0
        return resolve_keep_fraction(self.curation.keep_fraction, self.regime.contamination)


def dataset_key(spec: JobSpec) -> dict[str, Any]:
    testbed, end = spec.make_testbed(), spec.testbed.end
    return pool_key(spec.regime, spec.defects, testbed, spec.scale.pool_size, spec.seed, end)


def load_pool(spec: JobSpec) -> Dataset:
    size, testbed, end = spec.scale.pool_size, spec.make_testbed(), spec.testbed.end
    return cached_pool(spec.regime, spec.defects, testbed, size, spec.seed, spec.cache_dir, end)


def score_pool(spec: JobSpec, dataset: Dataset) -> np.ndarray:
    """Scores through the metric interface (views only); oracle and none apart."""
    return scored_pool(spec, dataset).scores


def scored_pool(spec: JobSpec, dataset: Dataset) -> Scored:
    """The scores and what computing them took (a study metric's once per pool: `scoring`)."""
    started = time.perf_counter()
    if spec.metric_name == ORACLE:
        return Scored(oracle_scores(dataset.ids, dataset.labels), time.perf_counter() - started)
    if spec.metric is None:
        return Scored(np.zeros(len(dataset.ids)), 0.0)
    # A metric that declares `needs_env` (Demo-SCORE) gets the simulator, never the labels.
    metric = with_env(spec.metric, EnvHandle.for_job(spec.make_testbed(), spec.seed))
    metric = with_reference(metric, lambda: shown_clean_set(spec, dataset).views())
    return scored(metric, shown_pool(dataset, spec.detection))


def shown_clean_set(spec: JobSpec, dataset: Dataset) -> Dataset:
    """The job's clean set (`metric.fit_on=clean_set`), truncated to the window its pool is shown in."""
    size, testbed, end = spec.detection.clean_set, spec.make_testbed(), spec.testbed.end
    clean = clean_set(spec.defects, testbed, size, spec.seed, spec.cache_dir, end)
    window = spec.detection.steps(dataset.demos)
    return shown_pool(clean, dataclasses.replace(spec.detection, truncate_t=window)) if window else clean


def curate(spec: JobSpec, dataset: Dataset, scores: np.ndarray, keep_fraction: float) -> pd.DataFrame:
    """The per-demo table: rank, kept, defect (joined by id after scoring), trained."""
    table = keep_top(rank_demos(dataset.ids, scores), keep_fraction)
    table["defect"] = dataset.labels.defects(list(table["demo_id"]))
    kept = list(table.loc[table["kept"], "demo_id"])
    rng = np.random.default_rng(np.random.SeedSequence([spec.seed, CURATION_SEED_TAG]))
    table["trained"] = table["demo_id"].isin(sample_training(kept, spec.scale.n_train, rng))
    lengths = {d.demo_id: d.length for d in dataset.demos}
    table["length"] = [lengths[i] for i in table["demo_id"]]  # the whole demo's, whatever the metric saw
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
        if not job.trains:
            return finish_job(job, None)
        bar = progress(total=spec.policy.steps, desc=f"train {job.name}")
        outcome = train_jobs([job], on_progress=bar.update)[0]
        bar.close()
        if isinstance(outcome, Exception):
            raise outcome
        return finish_job(job, outcome)


@dataclass
class Curated:
    """The detection stage's outputs: the pool, its scores and the per-demo curation table."""

    dataset: Dataset
    scores: np.ndarray
    table: pd.DataFrame
    score_seconds: float

    @property
    def train_ids(self) -> list[str]:
        return sorted(self.table.loc[self.table["trained"], "demo_id"])  # canonical order for training


def detection_stage(spec: JobSpec) -> Curated:
    """Pool -> scores -> curation table (rank, kept, defect, trained); no policy involved."""
    dataset = load_pool(spec)
    pool = scored_pool(spec, dataset)
    return Curated(dataset, pool.scores, curate(spec, dataset, pool.scores, spec.keep_fraction), pool.seconds)


def _detection_fields(spec: JobSpec, curated: Curated) -> dict[str, Any]:
    dataset, table = curated.dataset, curated.table
    is_clean = dataset.labels.is_clean(dataset.ids)
    # AUROC needs both classes; `none` scores nothing, so it has none to report.
    detect = spec.metric_name != NO_CURATION and is_clean.any() and not is_clean.all()
    kept = list(table.loc[table["kept"], "demo_id"])
    train_ids = curated.train_ids
    return {
        "regime": spec.regime.name,
        "metric": spec.metric_name,
        "seed": spec.seed,
        "scale": spec.scale.name,
        "stage": spec.stage,
        "variant": spec.variant,
        "variant_values": spec.variant_values,
        "reading": spec.reading,
        "config_hash": spec.config_hash,
        "auroc": auroc(curated.scores, is_clean) if detect else None,
        "auroc_by_defect": per_defect_auroc(curated.scores, dataset.labels.defects(dataset.ids))
        if detect
        else {},
        "n_train_demos": len(train_ids),
        "n_kept": len(kept),
        "pool_size": len(dataset.ids),
        "keep_fraction": spec.keep_fraction,
        "train_defect_share": float(np.mean([not dataset.labels[i].is_clean for i in train_ids])),
        "kept_defect_share": float(1 - is_clean[np.isin(dataset.ids, kept)].mean()),
        "score_seconds": curated.score_seconds,
        **length_fields(curated.scores, dataset, spec.detection, bool(detect)),
    }


@dataclass
class PreparedJob:
    """A job up to its training: the detection stage's outputs and the result fields they give."""

    spec: JobSpec
    curated: Curated
    fields: dict[str, Any]  # _detection_fields
    prepare_seconds: float

    @property
    def name(self) -> str:
        return f"{self.spec.regime.name}/{self.spec.metric_name}/{self.spec.seed}"

    @property
    def trains(self) -> bool:
        return self.spec.stage != DETECT


def prepare_job(spec: JobSpec) -> PreparedJob:
    """Pool, scores and curation: everything before training."""
    started = time.perf_counter()
    curated = detection_stage(spec)
    return PreparedJob(spec, curated, _detection_fields(spec, curated), time.perf_counter() - started)


def train_jobs(
    jobs: Sequence[PreparedJob], on_progress: Callable[[int], None] | None = None
) -> list[Outcome | None]:
    """The policies of jobs that share a learner, trained together; each outcome is the one it gets
    alone. A detect job trains nothing: its outcome is None."""
    training = [job for job in jobs if job.trains]
    if not training:
        return [None] * len(jobs)
    learner = training[0].spec.policy
    if any(job.spec.policy != learner for job in training):
        raise ValueError("jobs trained together must share one policy config")
    # Jobs whose curation kept the same demos of the same pool in the same order, with the same seed,
    # train the same policy (a detector that keeps exactly the oracle's set): it is trained once, and
    # each of them gets what it would get alone, since a policy's numbers do not depend on its stack.
    keys = [_training_key(job) for job in training]
    distinct = {key: job for key, job in zip(keys, training, strict=True)}
    demos = [job.curated.dataset.by_id(job.curated.train_ids) for job in distinct.values()]
    seeds = [job.spec.seed for job in distinct.values()]
    trained = dict(zip(distinct, train_policies(demos, learner, seeds, on_progress), strict=True))
    if on_progress is not None and len(distinct) < len(training):
        on_progress((len(training) - len(distinct)) * learner.steps)  # the shared ones are done too
    outcomes = iter(trained[key] for key in keys)
    return [next(outcomes) if job.trains else None for job in jobs]


def _training_key(job: PreparedJob) -> tuple[int, tuple[str, ...], int]:
    """What a job's policy depends on besides the shared learner: its pool (the one object a process
    holds per pool), the demos it trains on in their order, and its seed."""
    return id(job.curated.dataset), tuple(job.curated.train_ids), job.spec.seed


def finish_job(
    job: PreparedJob, trained: TrainResult | None, before_commit: Callable[[], None] | None = None
) -> JobResult:
    """Evaluate the trained policy and write the job's files; result.json last.

    A detect job (trained is None) writes its scores and detection fields only. `before_commit` runs
    just before result.json is written; an error it raises leaves the job unfinished."""
    commit = before_commit or (lambda: None)
    started = time.perf_counter()
    spec, fields = job.spec, job.fields
    if not job.trains:
        write_text(spec.out_dir / SCORES, job.curated.table.to_csv(index=False))
        write_examples(spec.out_dir / EXAMPLES, job.curated.dataset)
        result = JobResult(**fields, total_seconds=job.prepare_seconds + time.perf_counter() - started)
        commit()
        result.save(spec.out_dir / RESULT)
        return result
    if trained is None:
        raise ValueError(f"job {job.name} (stage={spec.stage}) needs a trained policy to finish")

    dataset, table = job.curated.dataset, job.curated.table
    testbed = spec.make_testbed()
    t0 = time.perf_counter()
    # One batch: the large evaluation, whose first n_rollouts episodes are the paper's protocol.
    episodes = eval_episodes(testbed, spec.seed, spec.scale.n_eval, spec.evaluation)
    large = evaluate(testbed, controller(trained.policy, spec.seed), *episodes)
    rollouts = large.head(spec.scale.n_rollouts)
    eval_seconds = time.perf_counter() - t0

    # Outputs only once the policy is evaluated: a job killed in training leaves nothing behind.
    write_text(spec.out_dir / SCORES, table.to_csv(index=False))
    write_examples(spec.out_dir / EXAMPLES, dataset)
    with atomic_path(spec.out_dir / POLICY) as tmp:
        torch.save(trained.policy.state_dict(), tmp)
    t0 = time.perf_counter()
    if spec.rerun.mode != "off":
        write_recording(
            spec.out_dir / RECORDING,
            job=f"{spec.regime.name}_{spec.metric_name}_seed{spec.seed}",
            testbed=testbed,
            dataset=dataset,
            table=table,
            losses=trained.losses,
            rollouts=rollouts,
            caps=spec.rerun,
        )
    record_seconds = time.perf_counter() - t0

    result = JobResult(
        **fields,
        success_rate=rollouts.success_rate,
        rollout_success=[bool(s) for s in rollouts.success],
        n_rollouts=spec.scale.n_rollouts,
        final_loss=float(trained.losses[-50:].mean()),
        train_samples_per_second=trained.samples / trained.seconds,
        train_seconds=trained.seconds,
        eval_seconds=eval_seconds,
        record_seconds=record_seconds,
        # a policy trained in a group of K is charged 1/K of the group's training time
        total_seconds=job.prepare_seconds + trained.seconds + time.perf_counter() - started,
        success_rate_large=large.success_rate,
        n_eval_large=spec.scale.n_eval,
        failure_modes=large.failure_shares(),
        selected_step=trained.selected_step,
        precision=resolve_precision(spec.policy.precision),
        train_group_size=trained.group_size,
        **mechanism_fields(large, testbed, spec.defects),
    )
    commit()
    result.save(spec.out_dir / RESULT)
    return result


def finished(out_dir: Path, config_hash: str) -> bool:
    """True if `out_dir` holds a complete result of this very config."""
    try:
        result = JobResult.load(out_dir / RESULT)
    except (OSError, CorruptResult):
        return False
    return result.status == "ok" and result.config_hash == config_hash
