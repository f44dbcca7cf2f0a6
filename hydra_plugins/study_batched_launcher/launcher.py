"""A Hydra launcher that trains the policies of a sweep's jobs in stacks, and is otherwise a job launcher.

    python -m study.run -m +experiment=paper            # selects it
    python -m study.run -m hydra/launcher=batched metric=knn,iforest ...

It composes every job of the sweep, groups the jobs that share a learner (the resolved `policy`
config and `threads`: nothing else shapes a policy's training) into balanced groups of at most
`group_size`, jobs of one pool side by side (the 9 conditions of a (regime, seed) in the paper
grid), puts the detect jobs (`stage=detect`) of one pool in one group (the pool then is built or
loaded once, and scored by each metric in turn), and runs each group in a worker process: every
job of the group goes through `begin_job` (validate, skip if finished, prepare) under its own
Hydra job context, the prepared jobs' policies are trained together (`train_group`), and every
job then goes through `end_job` (evaluate, write its folder) in its context again. These are the
very steps a single job runs (`study.pipeline.run.main`), and a policy's numbers do not depend
on the stack it was trained in, so job folders and results are the same as under any other
launcher. Study code is imported inside the workers only: Hydra imports every plugin module at
start-up, and this one stays light.
"""

from __future__ import annotations

import dataclasses
import functools
import io
import json
import logging
import os
import pickle
import sys
import time
from collections.abc import Callable, Hashable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NamedTuple

from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, JobStatus, configure_log, filter_overrides, run_job, setup_globals
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf, open_dict

from hydra_plugins.study_batched_launcher.compose import SweepComposer

log = logging.getLogger(__name__)


def _key(cfg: DictConfig, keys: Sequence[str]) -> Hashable:
    """The resolved values at `keys`; a config that does not resolve gets a key of its own."""
    try:
        values = {
            key: OmegaConf.to_container(cfg[key], resolve=True) if OmegaConf.is_config(cfg[key]) else cfg[key]
            for key in keys
        }
        return json.dumps(values, sort_keys=True, default=str)
    except Exception:  # the job's own validation reports it; here it only must not share a stack
        return object()


POOL_KEYS = ("regime", "defects", "sim", "testbed", "task", "scale", "seed")


def learner_key(cfg: DictConfig) -> Hashable:
    """What a job's training depends on besides its demos and seed: the policy config and threads."""
    return _key(cfg, ("policy", "threads"))


def pool_group(cfg: DictConfig) -> str:
    """What a job's pool depends on (`study.pipeline.job.dataset_key` and the scale): jobs that share a
    pool go side by side, so a group loads one cached pool and two workers rarely build the same one."""
    key = _key(cfg, POOL_KEYS)
    return key if isinstance(key, str) else ""


def run_order(cfg: DictConfig) -> tuple[float, str]:
    """Where a job runs in the sweep: seed by seed (an interrupted sweep then holds whole seeds of
    every cell, not every seed of a few cells), jobs of one pool side by side within a seed."""
    seed = OmegaConf.select(cfg, "seed", default=None)
    return (float(seed) if isinstance(seed, int | float) else float("inf"), pool_group(cfg))


def is_detect(cfg: DictConfig) -> bool:
    """A `stage=detect` job: it scores its pool and trains nothing."""
    return OmegaConf.select(cfg, "stage", default=None) == "detect"


class Placement(NamedTuple):
    """What grouping reads of a job: where it runs (`run_order`), what it trains with (`learner_key`;
    None for a detect job, which trains nothing)."""

    order: tuple[float, str]
    learner: Hashable | None

    @classmethod
    def of(cls, cfg: DictConfig) -> Placement:
        return cls(run_order(cfg), None if is_detect(cfg) else learner_key(cfg))


def job_groups(jobs: Sequence[Placement], size: int, workers: int) -> list[list[int]]:
    """Training jobs in balanced stacks of one learner (`balanced_groups`); detect jobs one group per
    pool, whatever its size, so a worker builds or loads the pool once and scores it with every metric.
    Groups in run order (`run_order` of their first job)."""
    order = [job.order for job in jobs]
    train = [i for i, job in enumerate(jobs) if job.learner is not None]
    detect = [i for i, job in enumerate(jobs) if job.learner is None]
    keys = [jobs[i].learner for i in train]
    groups = [[train[k] for k in g] for g in balanced_groups(keys, size, workers, [order[i] for i in train])]
    pools: dict[Hashable, list[int]] = {}
    for i in sorted(detect, key=lambda i: order[i]):
        pools.setdefault(order[i][1] or object(), []).append(i)  # "": unresolvable, a group of its own
    return sorted([*groups, *pools.values()], key=lambda g: order[g[0]])


def balanced_groups(
    keys: Sequence[Hashable], size: int, workers: int, order: Sequence[str] | None = None
) -> list[list[int]]:
    """Job indices in groups of at most `size` sharing a key, in sweep order or stably by `order`.

    Each key's jobs are split into near-equal groups whose count is a multiple of
    `workers` where it can be, so the workers finish together.
    """
    buckets: dict[Hashable, list[int]] = {}
    ranked = range(len(keys)) if order is None else sorted(range(len(keys)), key=lambda i: order[i])
    for index in ranked:
        buckets.setdefault(keys[index], []).append(index)
    groups = []
    for members in buckets.values():
        count = -(-len(members) // size)
        if count % workers:
            count = min(len(members), -(-count // workers) * workers)
        base, extra = divmod(len(members), count)
        start = 0
        for g in range(count):
            stop = start + base + (g < extra)
            groups.append(members[start:stop])
            start = stop
    return groups


def _run(context: HydraContext, cfg: DictConfig, task: Callable[[DictConfig], Any]) -> JobReturn:
    return run_job(
        hydra_context=context,
        task_function=task,
        config=cfg,
        job_dir_key="hydra.sweep.dir",
        job_subdir_key="hydra.sweep.subdir",
    )


def _end(end_job: Callable[..., str], job: Any, outcome: Any, cfg: DictConfig) -> str:
    return end_job(cfg, job, outcome)


def _detect(begin_job: Callable[..., Any], end_job: Callable[..., str], cfg: DictConfig) -> str:
    """A detect job's steps in one job context: it has nothing to train, so nothing to wait for."""
    job = begin_job(cfg)
    return job if isinstance(job, str) else end_job(cfg, job, None)


def _slim(ret: JobReturn) -> JobReturn:
    """A job's return without its two configs, which its folder's `.hydra/` keeps: the sweeper reads
    only the status and value, and unpickling 2 configs a job was most of the parent's work."""
    return dataclasses.replace(ret, cfg=None, hydra_cfg=None)


def run_group(
    pickled: list[bytes], context: HydraContext, state: dict[Any, Any], parent: int | None = None
) -> list[JobReturn]:
    """One group: begin every job, train the prepared ones together, end each (in a worker process).
    A detect job begins and ends in one job context (Hydra copies the whole config for each).

    `parent`: the sweep's pid, for a local worker; the worker ends if the sweep dies before it does
    (`study.pipeline.parent`). None where the group runs apart from the sweep (submitit)."""
    setup_globals()
    Singleton.set_state(state)
    if parent is not None and parent != os.getpid():
        from study.pipeline.parent import watch

        watch(parent)
    from study.pipeline.run import begin_job, end_job, train_group  # heavy: only where jobs run

    configs: list[DictConfig] = [pickle.loads(p) for p in pickled]
    returns: list[JobReturn | None] = [None] * len(configs)
    prepared = []
    for i, cfg in enumerate(configs):
        if is_detect(cfg):
            returns[i] = _run(context, cfg, functools.partial(_detect, begin_job, end_job))
            continue
        begun = _run(context, cfg, begin_job)
        if begun.status == JobStatus.COMPLETED and not isinstance(begun.return_value, str):
            prepared.append((i, begun.return_value))
        else:
            returns[i] = begun  # skipped, rejected or failed while preparing: done
    if prepared:
        outcomes = train_group([job for _, job in prepared])
        for (i, job), outcome in zip(prepared, outcomes, strict=True):
            returns[i] = _run(context, configs[i], functools.partial(_end, end_job, job, outcome))
    return [_slim(ret) for ret in returns]  # type: ignore[arg-type]  # every slot is filled above


EXECUTORS = ("loky", "submitit_local", "submitit_slurm")  # where a sweep's groups run


class BatchedLauncher(Launcher):
    composes_before_running = True  # `compose_jobs` runs for the whole batch first (see sweeper.py)

    def __init__(
        self, n_jobs: int = 2, group_size: int = 9, executor: str = "loky", submitit: Any = None
    ) -> None:
        for key, value in {"n_jobs": n_jobs, "group_size": group_size}.items():
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"hydra.launcher.{key}={value!r} is out of range: allowed integers >= 1")
        if executor not in EXECUTORS:
            raise ValueError(
                f"hydra.launcher.executor={executor!r} is out of range: allowed {', '.join(EXECUTORS)}"
            )
        self.n_jobs, self.group_size, self.executor = n_jobs, group_size, executor
        self.submitit = dict(submitit or {})
        self.config: DictConfig | None = None
        self.hydra_context: HydraContext | None = None
        self.task_function: TaskFunction | None = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.config, self.hydra_context, self.task_function = config, hydra_context, task_function

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        assert self.config is not None and self.hydra_context is not None
        setup_globals()
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        Path(str(self.config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
        for i, overrides in enumerate(job_overrides):
            log.info("\t#%d : %s", initial_job_idx + i, " ".join(filter_overrides(overrides)))
        state = Singleton.get_state()
        jobs = [(initial_job_idx + i, list(overrides)) for i, overrides in enumerate(job_overrides)]
        workers = min(self.n_jobs, len(jobs))
        with _workers(workers) as run:
            # The workers compose in parallel, each a contiguous share: a sweep's seeds (its innermost
            # key) then share one worker, which composes their defaults tree once. The parent groups.
            share = -(-len(jobs) // workers)
            parts = run(
                compose_jobs,
                [
                    (jobs[w * share : (w + 1) * share], self.hydra_context, self.config, state)
                    for w in range(workers)
                ],
            )
            composed = sorted((job for part in parts for job in part), key=lambda job: job.num)
            groups = job_groups([job.placement for job in composed], self.group_size, self.n_jobs)
            log.info(
                "Batched launcher: %d jobs in %d group(s) of at most %d, %d worker(s)",
                len(composed),
                len(groups),
                self.group_size,
                min(workers, len(groups)),
            )
            calls = [([composed[i].config for i in group], self.hydra_context, state) for group in groups]
            decide_precision()
            if self.executor == "loky":  # its workers are this process's children: they die with it
                results = run(run_group, [(*call, os.getpid()) for call in calls])
        if self.executor != "loky":
            folder = Path(str(self.config.hydra.sweep.dir)) / ".submitit"
            results = submit_groups(self.executor, calls, folder, self.submitit, self.n_jobs)
        returns: list[JobReturn | None] = [None] * len(composed)
        for group, result in zip(groups, results, strict=True):
            for i, ret in zip(group, result, strict=True):
                returns[i] = ret
        return returns  # type: ignore[return-value]  # every job is in exactly one group


def decide_precision() -> None:
    """Measure what `policy.precision=auto` means on this machine here, in the parent, before any
    group runs: the workers then read the cached decision instead of probing side by side."""
    from study.learn.precision import auto_precision

    auto_precision()


def submit_groups(
    executor: str, calls: list[tuple], folder: Path, params: dict[str, Any], n_jobs: int
) -> list[list[JobReturn]]:
    """`run_group` of each call through submitit: on Slurm one array (at most `array_parallelism`
    running), locally at most `n_jobs` processes at a time. A group that dies (killed, timed out) is
    named with its log, the others finish, and the sweep then fails: the same command resumes it,
    every finished job skipped by its own result check."""
    import submitit

    pool = submitit.AutoExecutor(folder=folder, cluster="local" if executor == "submitit_local" else "slurm")
    pool.update_parameters(
        name="demo-audit",
        timeout_min=params.get("timeout_min", 60),
        cpus_per_task=params.get("cpus_per_task", 1),
        mem_gb=params.get("mem_gb", 4),
        slurm_partition=params.get("partition"),
        slurm_account=params.get("account"),
        slurm_array_parallelism=params.get("array_parallelism", 64),
    )
    if executor == "submitit_slurm":
        jobs = pool.map_array(run_group, *zip(*calls, strict=True))
    else:
        jobs = _windowed(pool, calls, n_jobs)
    return _checked([_outcome(job) for job in jobs], folder)


def _windowed(pool: Any, calls: list[tuple], n_jobs: int, poll_s: float = 0.2) -> list[Any]:
    """Submit `run_group` of each call, at most `n_jobs` unfinished at a time; the jobs in call order."""
    jobs: list[Any] = []
    for call in calls:
        while sum(not job.done() for job in jobs) >= n_jobs:
            time.sleep(poll_s)
        jobs.append(pool.submit(run_group, *call))
    return jobs


def _outcome(job: Any) -> list[JobReturn] | BaseException:
    try:
        return job.result()
    except Exception as error:  # a killed or failed group: the others' outcomes are still collected
        log.error("job group %s failed: %s (its log: %s)", job.job_id, error, job.paths.stderr)
        return error


def _checked(outcomes: list[Any], folder: Path) -> list[list[JobReturn]]:
    failed = sum(isinstance(o, BaseException) for o in outcomes)
    if failed:
        raise RuntimeError(
            f"{failed} of {len(outcomes)} job group(s) did not finish (their logs are in {folder}); every "
            "other job is complete: run the same command again to resume the sweep"
        )
    return outcomes


class ComposedJob(NamedTuple):
    """A composed job as the parent holds it: its number, its placement and its config pickled. The
    parent groups by placement and forwards the bytes. Unpickling every config in the parent (5.7 ms
    each, then pickled again for its worker) and holding their millions of objects, which Python's
    collector rescanned on every full collection, were most of its CPU (51 of 55 s in `make severity`)."""

    num: int
    placement: Placement
    config: bytes


def compose_jobs(
    jobs: list[tuple[int, list[str]]], context: HydraContext, base: DictConfig, state: dict[Any, Any]
) -> list[ComposedJob]:
    """The sweep configs of (index, overrides) pairs, as hydra-joblib-launcher composes them (each
    defaults tree composed once: `compose.SweepComposer`)."""
    setup_globals()
    Singleton.set_state(state)
    composer = SweepComposer(context, base)
    composed = []
    for idx, overrides in jobs:
        cfg = composer.compose(overrides)
        with open_dict(cfg):
            cfg.hydra.job.id = f"{cfg.hydra.job.name}_{idx}"
            cfg.hydra.job.num = idx
        composed.append(ComposedJob(idx, Placement.of(cfg), pickled(cfg)))
    return composed


class _ConfigPickler(pickle.Pickler):
    """Pickle, naming a class by its module and name where that module now holds a twin of it.

    Hydra's plugin scan runs each plugin module again after `Singleton.set_state`, so the schema
    classes of the `hydra.launcher` and `hydra.sweeper` nodes (`BatchedLauncherConf`,
    `BasicSweeperConf`) are no longer the objects their modules hold: plain pickle refuses them, and
    cloudpickle pickles them by value, searching every loaded module for each of their methods (7 ms
    a config in a fresh worker, 240 ms in a process that has imported torch; this: 3 ms)."""

    def reducer_override(self, obj: Any) -> Any:
        if isinstance(obj, type) and _has_twin(obj):
            return get_class, (f"{obj.__module__}.{obj.__qualname__}",)
        return NotImplemented


def _has_twin(cls: type) -> bool:
    """Whether `cls`'s module holds, under its name, another definition of it (same dataclass fields)."""
    twin = getattr(sys.modules.get(cls.__module__), cls.__qualname__, None)
    return isinstance(twin, type) and twin is not cls and _fields(twin) == _fields(cls)


def _fields(cls: type) -> tuple[str, ...] | None:
    return tuple(f.name for f in dataclasses.fields(cls)) if dataclasses.is_dataclass(cls) else None


def pickled(cfg: DictConfig) -> bytes:
    """A composed config as bytes that `pickle.loads` turns back into it (in a worker too)."""
    buffer = io.BytesIO()
    _ConfigPickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(cfg)
    return buffer.getvalue()


@contextmanager
def _workers(n: int) -> Iterator[Callable[[Callable[..., Any], list[tuple]], list[Any]]]:
    """`run(fn, argument tuples)` -> results in order: in this process for n = 1, else in n loky
    processes (as hydra-joblib-launcher uses), kept for both of the launcher's rounds."""
    if n == 1:
        yield lambda fn, calls: [fn(*args) for args in calls]
        return
    from joblib import Parallel, delayed

    with Parallel(n_jobs=n, backend="loky") as parallel:
        yield lambda fn, calls: parallel(delayed(fn)(*args) for args in calls)
