"""Gather every job's result.json into one tidy table.

    python -m study.aggregate [--outputs DIR]

Writes `<outputs>/results.parquet` and `results.csv` (one row per finished
job, every config choice a column) and lists failed or unfinished jobs. Also
runs by itself at the end of every multirun (`AggregateOnMultirunEnd`).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any

import pandas as pd
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from study.atomic import atomic_path
from study.cli import one_line_errors
from study.pipeline import layout
from study.pipeline.config import project_path
from study.pipeline.integrity import whole_result
from study.pipeline.result import CorruptResult

log = logging.getLogger("study")
KEYS = ["scale", "regime", "metric", "variant", "seed"]
FAILED = ("failed", "rejected")


def _failure(job: Path) -> dict[str, Any] | None:
    try:
        return json.loads((job / layout.FAILURE).read_text()) | {"path": str(job)}
    except (OSError, ValueError, TypeError):
        return None


def collect(outputs: Path) -> tuple[pd.DataFrame, list[dict[str, Any]]]:
    """(results table, problems): a problem is a failed, rejected, corrupt or unfinished job folder.

    A result.json that is not a whole result of its folder's job (`integrity.whole_result`) counts as
    unfinished: it is warned about, naming the folder and what is wrong, and the rest aggregate.
    """
    rows, problems = [], []
    for job in layout.job_folders(outputs):
        failure = _failure(job)
        if failure is not None:
            problems.append(failure)
        if not (job / layout.RESULT).exists():
            if failure is None:
                problems.append({"path": str(job), "status": "unfinished"})
            continue
        try:
            result = whole_result(job)
        except CorruptResult as err:
            problems.append({"path": str(job), "status": "corrupt", "error": str(err)})
            continue
        rows.append(result.row() | {"path": str(job.relative_to(outputs))})
    table = pd.DataFrame(rows)
    if len(table):
        table = table.sort_values(KEYS, kind="mergesort").reset_index(drop=True)
    return table, problems


def _write_frame(table: pd.DataFrame, path: Path) -> None:
    with atomic_path(path) as tmp:
        if path.suffix == ".parquet":
            table.to_parquet(tmp, index=False)
        else:
            table.to_csv(tmp, index=False)


def aggregate(outputs: Path) -> tuple[pd.DataFrame, list[dict[str, Any]]]:
    table, problems = collect(outputs)
    outputs.mkdir(parents=True, exist_ok=True)
    for suffix in (".parquet", ".csv"):
        _write_frame(table, layout.results_path(outputs, suffix))
    log.info("results: %d finished jobs -> %s", len(table), layout.results_path(outputs))
    for p in problems:
        log.warning("job %s: %s %s", p["path"], p.get("status"), p.get("error", ""))
    return table, problems


class AggregateOnMultirunEnd(Callback):
    """Hydra callback: aggregate after a sweep; exit non-zero if one of its jobs failed."""

    def __init__(self, outputs: str) -> None:
        self.outputs = Path(outputs)
        self.started = time.time()

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self.started = time.time()

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            _, problems = aggregate(self.outputs)
        except Exception as err:  # Hydra only warns of a callback's error: the sweep would exit 0
            table = layout.results_path(self.outputs)
            raise SystemExit(f"aggregating {self.outputs} failed, {table} is not updated: {err}") from err
        failed = [p for p in problems if p.get("status") in FAILED and p.get("time", 0) >= self.started]
        if failed:
            log.error("%d job(s) of this sweep failed; see their traceback.txt", len(failed))
            raise SystemExit(1)


@one_line_errors("study.aggregate")
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--outputs", default="outputs", help="outputs folder (relative: from the project root)"
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    outputs = Path(project_path(args.outputs))
    if not layout.runs_dir(outputs).is_dir():
        log.error("no runs under %s: run `python -m study.run -m ...` first, or pass --outputs", outputs)
        return 2
    _, problems = aggregate(outputs)
    return 1 if any(p.get("status") in FAILED for p in problems) else 0


if __name__ == "__main__":
    sys.exit(main())
