"""`python -m study.validate` (`make validate`): the instrument check.

    python -m study.validate [--outputs outputs] [--sims compliant rigid binary] [--policies mlp ...]
                             [--seeds 10] [--n-eval 500] [--conditions clean action_noise ...]
                             [--scale paper] [--jobs 1] [--collect]

Runs (or reads back) one job per gripper model x learner option x condition x seed, as one sweep
of the batched launcher (`+experiment=validate`, jobs under <outputs>/validate/runs/), then writes
<outputs>/validate/instrument.{parquet,csv} (the summary), jobs.{parquet,csv} (one row per job)
and expert.{parquet,csv}, and prints the summary. Exits 1 if a job failed, 2 on bad arguments.
`--collect` runs nothing: it rebuilds the tables from every finished job under the folder.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import pandas as pd
import torch

from study.atomic import atomic_path
from study.cli import one_line_errors
from study.pipeline import layout
from study.pipeline.config import default_choices, project_path
from study.validate.grid import CHECK_CONDITIONS, Cell, cells, collect_cells, options, run_sweep
from study.validate.summary import expert_table, instrument_table, meets_bar

DEFAULT_POLICIES = ("mlp",)  # plus the default learner (conf/config.yaml), added in `main`


def _write(table: pd.DataFrame, folder: Path, name: str) -> None:
    for suffix in (".parquet", ".csv"):
        with atomic_path(folder / f"{name}{suffix}") as tmp:
            table.to_parquet(tmp, index=False) if suffix == ".parquet" else table.to_csv(tmp, index=False)


def _report(todo: list[Cell], rows: list[dict[str, Any]], root: Path, started: float) -> None:
    """One line per cell: its success, and whether it was finished before this run (its result older)."""
    found = {(r["sim"], r["policy"], r["condition"], int(r["seed"])): r for r in rows}
    for k, cell in enumerate(todo, 1):
        row = found.get((cell.sim, cell.policy, cell.condition, cell.seed))
        if row is None:
            print(f"[{k}/{len(todo)}] {cell.name()}: not finished", flush=True)
            continue
        before = " (done before)" if (root / row["path"] / layout.RESULT).stat().st_mtime < started else ""
        success = f"{100 * row['success_rate_large']:.1f}% of {row['n_eval_large']}"
        print(f"[{k}/{len(todo)}] {cell.name()}: {success}{before}", flush=True)


def parse(argv: list[str] | None) -> argparse.Namespace:
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(
        prog="python -m study.validate", description=__doc__, formatter_class=fmt
    )
    parser.add_argument(
        "--outputs", default="outputs", help="outputs folder (relative: from the project root)"
    )
    parser.add_argument("--sims", nargs="+", default=None, help="conf/sim options (default: all)")
    parser.add_argument(
        "--policies", nargs="+", default=None, help="conf/policy options (default: mlp + default)"
    )
    parser.add_argument(
        "--conditions", nargs="+", default=list(CHECK_CONDITIONS), help="clean and/or injectors"
    )
    parser.add_argument("--seeds", type=int, default=10, help="training seeds 0..SEEDS-1 (>= 2 for an sd)")
    parser.add_argument("--n-eval", type=int, default=None, help="evaluation episodes (default: the scale's)")
    parser.add_argument("--scale", default="paper", help="conf/scale option: paper, or smoke for a quick run")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes of the batched launcher")
    parser.add_argument("--collect", action="store_true", help="only rebuild the tables from finished jobs")
    return parser.parse_args(argv)


@one_line_errors("study.validate")
def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    sims = args.sims or options("sim")
    policies = args.policies or list(dict.fromkeys([*DEFAULT_POLICIES, default_choices()["policy"]]))
    if args.seeds < 2 or args.jobs < 1 or (args.n_eval is not None and args.n_eval < 1):
        print("error: --seeds must be >= 2 (a between-seed sd), --jobs and --n-eval >= 1", file=sys.stderr)
        return 2
    try:
        todo = cells(sims, policies, args.conditions, range(args.seeds), args.scale)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    outputs = Path(project_path(args.outputs))
    folder = layout.validate_dir(outputs)
    collected = collect_cells(outputs)[0] if args.collect else []
    if args.collect and not collected:
        print(
            f"error: --collect found no finished instrument job under {folder}; run it first", file=sys.stderr
        )
        return 2
    folder.mkdir(parents=True, exist_ok=True)
    print(f"== instrument check: {'collect' if args.collect else len(todo)} jobs -> {folder}", flush=True)
    if args.collect:
        rows, failures = collected, []
        sims = list(dict.fromkeys(row["sim"] for row in rows)) or sims
    else:
        started = time.time()
        status = run_sweep(todo, outputs, args.n_eval, args.jobs)
        rows, problems = collect_cells(outputs)
        wanted = {(c.sim, c.policy, c.condition, c.seed) for c in todo}
        rows = [r for r in rows if (r["sim"], r["policy"], r["condition"], int(r["seed"])) in wanted]
        _report(todo, rows, folder, started)
        failures = [(p["path"], p.get("error") or p.get("status")) for p in problems]
        if status != 0 and not failures:
            failures = [("the sweep", f"exited with status {status}")]
    expert = expert_table(sims)
    jobs = _ordered(pd.DataFrame(rows))
    table = instrument_table(jobs)
    table["meets_bar"] = meets_bar(table)
    for name, frame in (("jobs", jobs), ("instrument", table), ("expert", expert)):
        _write(frame, folder, name)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(expert.to_string(index=False))
        print(table.round(2).to_string(index=False))
    print(f"written {folder / 'instrument.parquet'} (and .csv, jobs, expert)")
    for where, error in failures:
        print(f"error: {where}: {error}", file=sys.stderr)
    return 1 if failures else 0


def _ordered(jobs: pd.DataFrame) -> pd.DataFrame:
    """Jobs by option as first met, then condition in CHECK_CONDITIONS order, then seed."""
    if jobs.empty:
        return jobs
    rank = {c: k for k, c in enumerate(CHECK_CONDITIONS)}
    keys = jobs.assign(
        _sim=pd.factorize(jobs["sim"])[0],
        _policy=pd.factorize(jobs["policy"])[0],
        _condition=jobs["condition"].map(rank),
    )
    order = keys.sort_values(["_sim", "_policy", "_condition", "seed"], kind="mergesort").index
    return jobs.loc[order].reset_index(drop=True)


if __name__ == "__main__":
    sys.exit(main())
