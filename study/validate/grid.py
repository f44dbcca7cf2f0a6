"""The jobs of the instrument check: one per (gripper model, learner option, condition, seed).

A condition is `clean` (a pool of expert demos only) or one injector alone on 40% of the pool;
each job trains on N demos drawn from the whole pool (no curation), so a contaminated condition
measures what that defect does to the learner. Jobs are ordinary study jobs (`run_job`, rerun off)
under `<outputs>/validate/runs/`, keyed by a hash of their values and code, so a rerun of the
check skips the jobs it already finished.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from functools import cache
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from study.data.defects import INJECTORS, DefectParams, RegimeConfig
from study.learn.curation import CurationConfig
from study.learn.policy import PolicyConfig
from study.metrics import NO_CURATION
from study.pipeline import layout
from study.pipeline.config import CONF, ScaleConfig, register
from study.pipeline.job import JobSpec, finished, run_job
from study.pipeline.result import CorruptResult, JobResult
from study.pipeline.variant import variant_name
from study.provenance import code_digest, config_hash
from study.recording import RerunConfig
from study.sim.env import SimConfig

CLEAN = "clean"
CONDITIONS = (CLEAN, *INJECTORS)
CONTAMINATION = 0.4  # the paper's contamination rate, one injector at a time
JOB_CODE, SIDE_CHANNELS = "study.pipeline.job", ("study.recording", "study.progress", "study.atomic")


@dataclass(frozen=True)
class Cell:
    """One job of the check; `sim`, `policy` and `scale` name options of conf/<group>/."""

    sim: str
    policy: str
    condition: str
    seed: int
    scale: str = "paper"

    @property
    def variant(self) -> dict[str, str]:
        return {"sim": self.sim, "policy": self.policy}

    def folder(self, outputs: Path) -> Path:
        root = layout.validate_dir(outputs)
        return layout.job_dir(
            root, self.scale, self.condition, NO_CURATION, self.seed, variant_name(self.variant)
        )

    def name(self) -> str:
        return f"sim={self.sim} policy={self.policy} {self.condition} seed={self.seed}"


def options(group: str) -> list[str]:
    """The options of a conf group (conf/<group>/*.yaml), sorted."""
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def check_options(group: str, chosen: Iterable[str]) -> None:
    known = options(group)
    unknown = [c for c in chosen if c not in known]
    if unknown:
        raise ValueError(f"unknown {group} option(s) {', '.join(unknown)}; known: {', '.join(known)}")


def cells(
    sims: Sequence[str], policies: Sequence[str], conditions: Sequence[str], seeds: Sequence[int], scale: str
) -> list[Cell]:
    """Every job of the check, option by option (all seeds of a condition together)."""
    check_options("sim", sims)
    check_options("policy", policies)
    check_options("scale", [scale])
    bad = [c for c in conditions if c not in CONDITIONS]
    if bad:
        raise ValueError(f"unknown condition(s) {', '.join(bad)}; known: {', '.join(CONDITIONS)}")
    return [Cell(s, p, c, seed, scale) for s in sims for p in policies for c in conditions for seed in seeds]


def regime_of(condition: str) -> RegimeConfig:
    """`clean`: no defect at all; an injector's name: that injector alone on 40% of the pool."""
    if condition == CLEAN:
        return RegimeConfig(CLEAN, [], 0.0)
    return RegimeConfig(condition, [condition], CONTAMINATION)


@cache
def composed(sim: str, policy: str, scale: str) -> tuple[SimConfig, PolicyConfig, ScaleConfig, DefectParams]:
    """The typed values the study's own config composes for these options."""
    register()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("config", overrides=[f"sim={sim}", f"policy={policy}", f"scale={scale}"])
    typed = OmegaConf.to_object(cfg)
    return typed.sim, typed.policy, typed.scale, typed.defects


def spec_of(cell: Cell, outputs: Path, n_eval: int | None = None) -> JobSpec:
    sim, policy, scale, defects = composed(cell.sim, cell.policy, cell.scale)
    if n_eval is not None:
        scale = ScaleConfig(scale.name, scale.pool_size, scale.n_train, min(scale.n_rollouts, n_eval), n_eval)
    regime = regime_of(cell.condition)
    values = {
        "sim": asdict(sim),
        "policy": asdict(policy),
        "scale": asdict(scale),
        "defects": asdict(defects),
        "regime": asdict(regime),
        "seed": cell.seed,
        "code": code_digest(JOB_CODE, SIDE_CHANNELS),
    }
    return JobSpec(
        regime=regime,
        metric_name=NO_CURATION,
        metric=None,
        seed=cell.seed,
        sim=sim,
        defects=defects,
        policy=policy,
        scale=scale,
        curation=CurationConfig(),
        rerun=RerunConfig(mode="off"),
        out_dir=cell.folder(outputs),
        cache_dir=layout.cache_dir(layout.validate_dir(outputs)),
        config_hash=config_hash(values),
        variant=variant_name(cell.variant),
        variant_values=cell.variant,
    )


def run_cell(cell: Cell, outputs: Path, n_eval: int | None = None) -> tuple[dict[str, Any], bool]:
    """(the job's results row, whether it ran now); a finished job of the same hash is read back."""
    spec = spec_of(cell, outputs, n_eval)
    result_path = spec.out_dir / layout.RESULT
    if finished(spec.out_dir, spec.config_hash):
        return _row(JobResult.load(result_path), cell), False
    result_path.unlink(missing_ok=True)
    return _row(run_job(spec), cell), True


def _row(result: JobResult, cell: Cell) -> dict[str, Any]:
    return result.row() | {"sim": cell.sim, "policy": cell.policy, "condition": cell.condition}


def collect(outputs: Path) -> list[dict[str, Any]]:
    """The rows of every finished job of the check under `outputs`, whatever run made them."""
    rows = []
    for folder in layout.job_folders(layout.validate_dir(outputs)):
        try:
            result = JobResult.load(folder / layout.RESULT)
        except (OSError, CorruptResult):
            continue
        values = result.variant_values
        cell = Cell(values["sim"], values["policy"], result.regime, result.seed, result.scale)
        rows.append(_row(result, cell))
    return rows


Report = Callable[[int, int, Cell, dict[str, Any] | None, str], None]


def run_cells(
    todo: Sequence[Cell], outputs: Path, n_eval: int | None, jobs: int, report: Report
) -> tuple[list[dict[str, Any]], list[tuple[Cell, str]]]:
    """Run (or read back) every cell; `report(k, total, cell, row or None, note)` after each one.
    Returns the rows and the failures (cell, error); a failure does not stop the others."""
    rows, failures = [], []
    for k, (cell, row, note) in enumerate(_each(todo, outputs, n_eval, jobs), 1):
        if row is None:
            failures.append((cell, note))
        else:
            rows.append(row)
        report(k, len(todo), cell, row, note)
    return rows, failures


def _each(
    todo: Sequence[Cell], outputs: Path, n_eval: int | None, jobs: int
) -> Iterator[tuple[Cell, dict[str, Any] | None, str]]:
    if jobs <= 1:
        for cell in todo:
            yield _guarded(cell, outputs, n_eval)
        return
    # spawn: fresh interpreters, each job setting its own single-thread limits
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures = [pool.submit(_guarded, cell, outputs, n_eval) for cell in todo]
        for future in as_completed(futures):
            yield future.result()


def _guarded(cell: Cell, outputs: Path, n_eval: int | None) -> tuple[Cell, dict[str, Any] | None, str]:
    try:
        row, ran = run_cell(cell, outputs, n_eval)
    except Exception as err:  # noqa: BLE001 - one failed job is reported, the check goes on
        return cell, None, f"FAILED: {type(err).__name__}: {err}"
    return cell, row, "" if ran else "done before"
