"""Hydra entry point: `python -m study.run [-m] key=value ...`.

The Hydra edge of a job (with `config.py`, which composes configs for code outside
`@hydra.main`, and the batched launcher): it turns the composed config into a
typed `JobSpec` (rejecting a bad value before any work and before touching the
job folder), skips a job that already finished under the same config, and
records a failure (traceback in the job folder) instead of losing it.
"""

from __future__ import annotations

import copy
import difflib
import functools
import json
import logging
import time
import traceback
from collections.abc import Mapping
from dataclasses import is_dataclass
from pathlib import Path
from typing import Any, get_type_hints

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.errors import InstantiationException
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from study.atomic import write_problem, write_text
from study.checks import ConfigError
from study.cli import one_line_errors, typo_hints
from study.data.defects import make_dataset
from study.learn.batched import Outcome
from study.metrics import CONDITIONS, DETECTORS, METRICS
from study.metrics.base import EnvHandle, with_env
from study.metrics.interface import PROBE_SIZE, check_behaviour, check_declaration
from study.pipeline import layout, lock
from study.pipeline.config import CONF, FULL, StudyConfig, job_variant, outputs_dir, register
from study.pipeline.fingerprint import check_commit, job_hash
from study.pipeline.integrity import unfinished_reason
from study.pipeline.job import (
    JobSpec,
    PreparedJob,
    finish_job,
    job_threads,
    prepare_job,
    train_jobs,
)
from study.pipeline.reading import explicit_metric_keys, metric_config
from study.pipeline.result import JobResult
from study.pipeline.variant import variant_name
from study.progress import progress

log = logging.getLogger("study")
HYDRA_MADE = {"run.log"}  # what Hydra writes into a job folder before our code runs
METRIC_KEYS = {"_target_", "name"}  # all that `oracle` and `none` may hold: they have no parameters

PROBE_SEED_TAG = 271_828  # the interface probe's pool shares no random stream with the job's pool

register()


def unknown_keys(node: DictConfig, schema: type = StudyConfig, prefix: str = "") -> list[str]:
    """Keys the schema does not know (a `+policy.lrr=1` typo), each with the nearest known key."""
    hints = get_type_hints(schema)
    problems = []
    for key in node:
        if key not in hints:
            close = difflib.get_close_matches(str(key), list(hints), n=1)
            problems.append(f"{prefix}{key}" + (f" (did you mean {prefix}{close[0]}?)" if close else ""))
        elif is_dataclass(hints[key]) and isinstance(node[key], DictConfig):
            problems += unknown_keys(node[key], hints[key], f"{prefix}{key}.")
    return problems


def build_spec(cfg: DictConfig, out_dir: Path, runtime_choices: Mapping[str, Any] | None = None) -> JobSpec:
    """Typed values for the job; every range check runs here, before any work."""
    unknown = unknown_keys(cfg)
    if cfg.metric.get("_target_") is None:
        unknown += [f"metric.{k}" for k in cfg.metric if k not in METRIC_KEYS]
    if unknown:
        raise ConfigError(
            f"unknown config key(s): {', '.join(unknown)}; see `python -m study.run --cfg job` for the keys"
        )
    typed = OmegaConf.to_object(cfg)
    metric_cfg = metric_config(cfg.metric, cfg.reading, DETECTORS, explicit_metric_keys(task_overrides()))
    metric = None if metric_cfg.get("_target_") is None else _build_metric(metric_cfg)
    variant = job_variant(cfg, runtime_choices)
    return JobSpec(
        regime=typed.regime,
        metric_name=str(metric_cfg.name),
        metric=metric,
        seed=typed.seed,
        sim=typed.sim,
        defects=typed.defects,
        policy=typed.policy,
        scale=typed.scale,
        curation=typed.curation,
        rerun=typed.rerun,
        out_dir=out_dir,
        cache_dir=layout.cache_dir(outputs_dir(cfg)),
        config_hash=job_hash(cfg),
        threads=typed.threads,
        stage=typed.stage,
        variant=variant_name(variant),
        variant_values=variant,
        reading=typed.reading.name,
        evaluation=typed.evaluation,
        testbed=typed.testbed,
        task=typed.task,
        detection=typed.detection,
    )


def task_overrides() -> list[str]:
    """The command line's overrides of this job (Hydra's record), or none outside a Hydra run."""
    return [str(o) for o in HydraConfig.get().overrides.task] if HydraConfig.initialized() else []


def _build_metric(metric_cfg: DictConfig) -> Any:
    """The metric its YAML names: `_target_` called with every other key (`name` included)."""
    try:
        return instantiate(metric_cfg, _convert_="all")
    except InstantiationException as err:
        if isinstance(err.__cause__, ValueError):
            raise  # a parameter out of range: the metric's own message names the key
        cause = err.__cause__
        if isinstance(cause, TypeError) and "argument" not in str(cause):  # not a YAML key it lacks
            raise ConfigError(  # a value of the wrong type (metric.training.lr=abc): the value, not an import
                f"metric={metric_cfg.name}: a parameter has a value of the wrong type ({cause}); check "
                f"the metric.* values you set against conf/metric/{metric_cfg.name}.yaml"
            ) from err
        raise ConfigError(
            f"metric={metric_cfg.name}: cannot build {metric_cfg._target_} ({err}). Its module must be "
            "importable (`pip install -e <your package>` or PYTHONPATH), and its YAML keys other than "
            "`_target_` are its keyword arguments, `name` included"
        ) from err


def check_metric(spec: JobSpec) -> None:
    """A metric from outside the study must keep the interface (`study.metrics.interface.RULES`):
    checked on a probe pool of the job's testbed and regime before the job builds, scores or
    trains anything. The study's own metrics are held to the same rules by the test suite. A policy
    whose history or chunk outlasts an episode is refused here too (it needs the testbed's horizon)."""
    if spec.stage == FULL:
        spec.policy.check_horizon(spec.make_testbed().horizon)
    metric = spec.metric
    if metric is None or type(metric) in METRICS.values():
        return
    check_declaration(metric, spec.metric_name, taken=CONDITIONS)
    probe_seed = int(np.random.SeedSequence([spec.seed, PROBE_SEED_TAG]).generate_state(1)[0])
    testbed = spec.make_testbed()
    probe = make_dataset(spec.regime, spec.defects, testbed, PROBE_SIZE, probe_seed)
    check_behaviour(with_env(metric, EnvHandle.for_job(testbed, spec.seed)), probe.views(), spec.seed)


class RejectBeforeRun(Callback):
    """Hydra callback: a single run's config is checked before Hydra makes its job folder, so a
    rejected config creates nothing (not even `runs/` under a fresh `paths.outputs`). In a multirun
    `begin_job` checks each job and records a rejection in its folder, as the sweep reports it."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        task = copy.deepcopy(config)
        with read_write(task), open_dict(task):
            del task["hydra"]
        HydraConfig.instance().set_config(config)  # as run_job will: the baseline reads its search path
        try:
            check_metric(build_spec(task, Path(config.hydra.run.dir), config.hydra.runtime.choices))
        except Exception as err:  # as SystemExit: Hydra warns of a callback's exception and runs on
            raise SystemExit(f"config rejected: {err}") from err


def _summary(result: JobResult) -> str:
    auroc = "  n/a" if result.auroc is None else f"{result.auroc:.3f}"
    success = "n/a (detect only)" if result.success_rate is None else f"{result.success_rate:.2f}"
    return (
        f"{result.regime}/{result.metric}/seed={result.seed}: AUROC {auroc}  "
        f"success {success}  {result.total_seconds:.1f} s"
    )


def _discard_if_empty(out_dir: Path, outputs: Path) -> None:
    """Remove a job folder that holds nothing but what Hydra put there, and its emptied parents."""
    if out_dir.is_dir() and {p.name for p in out_dir.iterdir()} <= HYDRA_MADE:
        for path in out_dir.iterdir():
            path.unlink()
        out_dir.rmdir()
    runs = layout.runs_dir(outputs)
    for parent in out_dir.parents:
        if parent == runs or runs not in parent.parents or any(parent.iterdir()):
            break
        parent.rmdir()


def _record_failure(out_dir: Path, cfg: DictConfig, err: BaseException, *, keep_result: bool) -> None:
    """failure.json and traceback.txt; a failed run of this config also invalidates its old result."""
    if not keep_result:
        (out_dir / layout.RESULT).unlink(missing_ok=True)
    write_text(out_dir / layout.TRACEBACK, "".join(traceback.format_exception(err)))
    failure = {
        "regime": cfg.regime.name,
        "metric": cfg.metric.name,
        "seed": cfg.seed,
        "status": "rejected" if keep_result else "failed",
        "error": f"{type(err).__name__}: {err}",
        "time": time.time(),
    }
    write_text(out_dir / layout.FAILURE, json.dumps(failure, indent=2))


def _write_config(out_dir: Path, cfg: DictConfig, overrides: list[str]) -> None:
    """The accepted job's resolved config and the overrides that made it (replaces Hydra's .hydra/)."""
    write_text(out_dir / layout.CONFIG, f"# overrides: {' '.join(overrides)}\n" + OmegaConf.to_yaml(cfg))


@typo_hints("study.run", StudyConfig)
@hydra.main(version_base="1.3", config_path=str(CONF), config_name="config")
@one_line_errors("study.run")
def main(cfg: DictConfig) -> str:
    """Run one job. In a multirun a failure is recorded and the sweep goes on
    (the aggregate callback then exits non-zero); a single run re-raises.

    The job runs as `begin_job` -> `train_group` -> `end_job`, the three steps the
    batched launcher (`hydra/launcher=batched`) runs for a group of jobs at once.
    """
    job = begin_job(cfg)
    if isinstance(job, str):
        return job
    return end_job(cfg, job, train_group([job])[0])


def _is_multirun() -> bool:
    return HydraConfig.get().mode == RunMode.MULTIRUN


def _name(cfg: DictConfig) -> str:
    return f"{cfg.regime.name}/{cfg.metric.name}/seed={cfg.seed}"


def begin_job(cfg: DictConfig) -> PreparedJob | str:
    """Validate, lock the job folder, skip a finished job, write config.yaml, prepare (pool, scores,
    curation). A job another process holds the lock of is skipped: two sweeps share the work.

    Returns the prepared job (its folder still locked, until `end_job`), or the job's status if it
    ends here ("skipped", "failed").
    """
    hydra_cfg = HydraConfig.get()
    out_dir = Path(hydra_cfg.runtime.output_dir)
    multirun, name = _is_multirun(), _name(cfg)
    try:
        spec = build_spec(cfg, out_dir, hydra_cfg.runtime.choices)
        check_metric(spec)
    except Exception as err:
        # Rejected before any work: never touch a finished result that lives in this folder.
        if multirun:
            log.error("%s: config rejected: %s", name, err)
            if lock.try_lock(out_dir):  # else the process that holds it records what it makes of the job
                try:
                    _record_failure(out_dir, cfg, err, keep_result=True)
                finally:
                    lock.unlock(out_dir)
            return "failed"
        _discard_if_empty(out_dir, outputs_dir(cfg))  # `RejectBeforeRun` has usually refused it already
        raise SystemExit(f"config rejected: {err}") from err
    locked = _try_lock(out_dir, name, multirun)
    if locked == "failed":
        return "failed"
    if not locked:
        log.info("%s: running in another process, skipped (%s is locked)", name, out_dir / layout.LOCK)
        return "skipped"
    try:
        job = _begin_locked(spec, cfg, list(hydra_cfg.overrides.task))
    except BaseException:
        lock.unlock(out_dir)
        raise
    if isinstance(job, str):
        lock.unlock(out_dir)
    return job


def _try_lock(out_dir: Path, name: str, multirun: bool) -> bool | str:
    """`lock.try_lock`, or "failed" where a read-only or full folder refuses even the lock file (a single
    run then exits with `write_problem`'s line; nothing can be recorded in that folder)."""
    try:
        return lock.try_lock(out_dir)
    except OSError as err:
        if (line := write_problem(err)) is None:
            raise
        log.error("%s: FAILED: %s", name, line)
        if not multirun:
            raise SystemExit(f"{name}: FAILED: {line}") from err
        return "failed"


def _begin_locked(spec: JobSpec, cfg: DictConfig, overrides: list[str]) -> PreparedJob | str:
    out_dir, name = spec.out_dir, _name(cfg)
    reason = unfinished_reason(out_dir, spec.config_hash)
    if reason is None:
        log.info("%s: already finished with this config, skipped (%s)", name, out_dir / layout.RESULT)
        (out_dir / layout.FAILURE).unlink(missing_ok=True)
        return "skipped"
    if (out_dir / layout.RESULT).exists():
        log.warning("%s: redone: %s", name, reason)
    (out_dir / layout.RESULT).unlink(missing_ok=True)  # a result of another config is stale
    try:
        _write_config(out_dir, cfg, overrides)
        with job_threads(spec.threads):
            return prepare_job(spec)
    except Exception as err:
        return _failed(out_dir, cfg, err)


def train_group(jobs: list[PreparedJob]) -> list[Outcome | Exception | None]:
    """Train the policies of prepared jobs that share a learner, together; an error fails them all.

    A detect job (`stage=detect`) has nothing to train: its entry is None."""
    training = [job for job in jobs if job.trains]
    if not training:
        return [None] * len(jobs)
    names = ", ".join(job.name for job in training[:3]) + (", ..." if len(training) > 3 else "")
    bar = progress(total=training[0].spec.policy.steps * len(training), desc=f"train {names}")
    try:
        with job_threads(training[0].spec.threads):
            return list(train_jobs(jobs, on_progress=bar.update))
    except Exception as err:  # a policy that diverges fails alone; this is an error of the whole stack
        log.error("training of %d job(s) failed: %s", len(training), err)
        return [err if job.trains else None for job in jobs]
    finally:
        bar.close()


def end_job(cfg: DictConfig, job: PreparedJob, trained: Outcome | Exception | None) -> str:
    """Evaluate and write the job's outputs (result.json last), or record its training failure;
    then release the job folder's lock."""
    try:
        return _end_locked(cfg, job, trained)
    finally:
        lock.unlock(job.spec.out_dir)


def _end_locked(cfg: DictConfig, job: PreparedJob, trained: Outcome | Exception | None) -> str:
    out_dir = job.spec.out_dir
    if isinstance(trained, Exception):
        return _failed(out_dir, cfg, trained)
    try:
        with job_threads(job.spec.threads):
            result = finish_job(job, trained, before_commit=functools.partial(check_commit, cfg, job.spec))
    except Exception as err:
        return _failed(out_dir, cfg, err)
    (out_dir / layout.FAILURE).unlink(missing_ok=True)
    log.info(_summary(result))
    return "ok"


def _failed(out_dir: Path, cfg: DictConfig, err: Exception) -> str:
    """Record a job that failed after it was accepted; a single run re-raises, a multirun goes on.
    A full disk or an unwritable folder is one line (`write_problem`), in the log and on exit."""
    try:
        _record_failure(out_dir, cfg, err, keep_result=False)
    except OSError as unrecorded:  # the disk that failed the job may refuse its failure record too
        why = write_problem(unrecorded) or unrecorded
        log.error("%s: its failure could not be recorded: %s", _name(cfg), why)
    line = write_problem(err)
    log.error("%s: FAILED: %s", _name(cfg), line or err)
    if not _is_multirun():
        if line is not None:
            raise SystemExit(f"{_name(cfg)}: FAILED: {line}") from err
        raise err
    return "failed"


if __name__ == "__main__":
    main()
