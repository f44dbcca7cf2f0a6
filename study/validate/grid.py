"""The jobs of the instrument check: one per (gripper model, learner option, condition, seed).

A condition is `clean` (a pool of expert demos only) or one injector alone on 40% of the pool;
each job trains on N demos drawn from the whole pool (no curation), so a contaminated condition
measures what that defect does to the learner. Jobs are ordinary study jobs (`run_job`, rerun off)
under `<outputs>/validate/runs/`, keyed by a hash of their values and code, so a rerun of the
check skips the jobs it already finished.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from study.data.defects import INJECTORS, RegimeConfig
from study.data.demos import CLEAN
from study.metrics import NO_CURATION
from study.pipeline import layout
from study.pipeline.config import CONF, composed, composed_regime
from study.pipeline.job import JobSpec, finished, run_job
from study.pipeline.result import CorruptResult, JobResult
from study.pipeline.run import build_spec
from study.pipeline.variant import RENAMED, current_choice, variant_name

CHECK_CONDITIONS = (CLEAN, *INJECTORS)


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
    """The options of a conf group (conf/<group>/*.yaml), sorted; an old name of a renamed one is left out."""
    return sorted(p.stem for p in (CONF / group).glob("*.yaml") if p.stem not in RENAMED.get(group, {}))


def check_options(group: str, chosen: Iterable[str]) -> None:
    known = options(group)
    unknown = [c for c in chosen if c not in known]
    if unknown:
        raise ValueError(f"unknown {group} option(s) {', '.join(unknown)}; known: {', '.join(known)}")


def cells(
    sims: Sequence[str], policies: Sequence[str], conditions: Sequence[str], seeds: Sequence[int], scale: str
) -> list[Cell]:
    """Every job of the check, option by option (all seeds of a condition together)."""
    sims = [current_choice("sim", s) for s in sims]
    check_options("sim", sims)
    check_options("policy", policies)
    check_options("scale", [scale])
    bad = [c for c in conditions if c not in CHECK_CONDITIONS]
    if bad:
        raise ValueError(f"unknown condition(s) {', '.join(bad)}; known: {', '.join(CHECK_CONDITIONS)}")
    return [Cell(s, p, c, seed, scale) for s in sims for p in policies for c in conditions for seed in seeds]


def regime_of(condition: str) -> RegimeConfig:
    """`clean`: no defect at all; an injector's name: that injector alone on 40% of the pool
    (conf/regime/<condition>.yaml)."""
    return composed_regime(condition)


def overrides_of(cell: Cell, outputs: Path) -> list[str]:
    """The study config's overrides of a cell: `clean` is conf/regime/clean.yaml (no defect at all), an
    injector's name its own regime (that injector alone on 40% of the pool), trained without curation."""
    chosen = [f"sim={cell.sim}", f"policy={cell.policy}", f"scale={cell.scale}", f"regime={cell.condition}"]
    return chosen + [
        f"metric={NO_CURATION}",
        f"seed={cell.seed}",
        "rerun=off",
        f"paths.outputs={layout.validate_dir(outputs)}",
    ]


def spec_of(cell: Cell, outputs: Path, n_eval: int | None = None) -> JobSpec:
    """The cell's job, built as `python -m study.run` builds it, in the cell's folder under its name."""
    overrides = overrides_of(cell, outputs)
    if n_eval is not None:
        n_rollouts = int(composed(overrides).scale.n_rollouts)
        overrides += [f"scale.n_eval={n_eval}", f"scale.n_rollouts={min(n_rollouts, n_eval)}"]
    spec = build_spec(composed(overrides), cell.folder(outputs))
    return dataclasses.replace(spec, variant=variant_name(cell.variant), variant_values=cell.variant)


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


def collect_cells(outputs: Path) -> list[dict[str, Any]]:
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
