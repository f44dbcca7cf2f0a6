"""The jobs of the instrument check: one per (gripper model, learner option, condition, seed).

A condition is `clean` (a pool of expert demos only) or one injector alone on 40% of the pool;
each job trains on N demos drawn from the whole pool (no curation), so a contaminated condition
measures what that defect does to the learner. The check is a sweep of ordinary study jobs,
`+experiment=validate` on the batched launcher under `<outputs>/validate/`: the study's own
folders, hashes, resume and integrity checks, read back through `study.pipeline.aggregate`.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from study.data.defects import INJECTORS, RegimeConfig
from study.data.demos import CLEAN
from study.metrics import NO_CURATION
from study.pipeline import layout
from study.pipeline.aggregate import collect
from study.pipeline.config import CONF, PROJECT_ROOT, composed, composed_regime, default_choices
from study.pipeline.variant import RENAMED, current_choice

CHECK_CONDITIONS = (CLEAN, *INJECTORS)
EXPERIMENT = "validate"  # conf/experiment/validate.yaml: the whole check's sweep


@dataclass(frozen=True)
class Cell:
    """One job of the check; `sim`, `policy` and `scale` name options of conf/<group>/."""

    sim: str
    policy: str
    condition: str
    seed: int
    scale: str = "paper"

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


def sweep_overrides(todo: Sequence[Cell], outputs: Path, n_eval: int | None, jobs: int) -> list[str]:
    """`python -m study.run -m` arguments that run exactly the cells `todo` (a full grid of options)."""
    axes = {
        "sim": [c.sim for c in todo],
        "policy": [c.policy for c in todo],
        "regime": [c.condition for c in todo],
        "seed": [str(c.seed) for c in todo],
    }
    values = {key: ",".join(dict.fromkeys(v)) for key, v in axes.items()}
    scale = todo[0].scale
    chosen = [f"+experiment={EXPERIMENT}", *(f"{k}={v}" for k, v in values.items()), f"scale={scale}"]
    if n_eval is not None:
        n_rollouts = int(composed([f"scale={scale}"]).scale.n_rollouts)
        chosen += [f"scale.n_eval={n_eval}", f"scale.n_rollouts={min(n_rollouts, n_eval)}"]
    return [*chosen, f"paths.outputs={layout.validate_dir(outputs)}", f"hydra.launcher.n_jobs={jobs}"]


def run_sweep(todo: Sequence[Cell], outputs: Path, n_eval: int | None, jobs: int) -> int:
    """Run the cells as one sweep of the batched launcher (finished jobs are read back); its exit status."""
    command = [sys.executable, "-m", "study.run", "-m", *sweep_overrides(todo, outputs, n_eval, jobs)]
    return subprocess.run(command, cwd=PROJECT_ROOT, check=False).returncode


def collect_cells(outputs: Path) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(the rows of every finished job of the check under `outputs`, the folders that failed or are not
    whole): each row with its sim and policy options (the defaults where its variant names none)."""
    table, problems = collect(layout.validate_dir(outputs))
    if table.empty:
        return [], problems
    defaults = default_choices()
    rows = []
    for row in table.to_dict("records"):
        if row.get("metric") != NO_CURATION or row.get("regime") not in CHECK_CONDITIONS:
            continue
        sim, policy = (row.get(g) if isinstance(row.get(g), str) else defaults[g] for g in ("sim", "policy"))
        rows.append(row | {"sim": current_choice("sim", sim), "policy": policy, "condition": row["regime"]})
    return rows, problems
