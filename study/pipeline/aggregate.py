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
from study.pipeline.config import project_path

log = logging.getLogger("study")
KEYS = ["regime", "metric", "seed", "scale"]


def _row(result: dict[str, Any]) -> dict[str, Any]:
    row = {k: v for k, v in result.items() if not isinstance(v, (list, dict))}
    for defect, value in result.get("auroc_by_defect", {}).items():
        row[f"auroc_{defect}"] = value
    return row


def collect(outputs: Path) -> tuple[pd.DataFrame, list[dict[str, Any]]]:
    """(results table, problems): a problem is a failed or unfinished job folder."""
    runs = outputs / "runs"
    rows, problems = [], []
    for job in sorted(p.parent for p in runs.glob("*/*/seed=*/.hydra")):
        result, failure = job / "result.json", job / "failure.json"
        if result.exists():
            rows.append(_row(json.loads(result.read_text())) | {"path": str(job.relative_to(outputs))})
        elif failure.exists():
            problems.append(json.loads(failure.read_text()) | {"path": str(job)})
        else:
            problems.append({"path": str(job), "status": "unfinished"})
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
        _write_frame(table, outputs / f"results{suffix}")
    log.info("results: %d finished jobs -> %s", len(table), outputs / "results.parquet")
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
        _, problems = aggregate(self.outputs)
        failed = [p for p in problems if p.get("status") == "failed" and p.get("time", 0) >= self.started]
        if failed:
            log.error("%d job(s) of this sweep failed; see their traceback.txt", len(failed))
            raise SystemExit(1)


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
    if not (outputs / "runs").is_dir():
        log.error("no runs under %s: run `python -m study.run -m ...` first, or pass --outputs", outputs)
        return 2
    _, problems = aggregate(outputs)
    return 1 if any(p.get("status") == "failed" for p in problems) else 0


if __name__ == "__main__":
    sys.exit(main())
