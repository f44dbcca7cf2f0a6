"""Which readings' jobs compute the same thing, so that each computation runs once.

A reading that leaves a metric and the pool as an earlier reading has them (`author_code` sets no
pool option, so its `oracle` and `none` are `ours`'s; `paper_fit` reads alignment as
`author_code` does) makes jobs that differ from that reading's only in their name and folder.
`job_sources` finds, for every (reading, condition), the first reading in `READINGS` order whose
job config is equal once the reading's name is set aside; the readings sweep runs only the jobs
that are their own source, and the claims map reads the others from their source's folder.

    python -m study.fit.shared --outputs OUT   # writes OUT/fit/job_sources.csv; prints the sweeps
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Any

import pandas as pd
from omegaconf import OmegaConf

from study import atomic
from study.cli import one_line_errors
from study.data.defects import PAPER_REGIMES
from study.metrics import DETECTORS, PAPER_CONDITIONS
from study.pipeline.config import composed, hydra_session
from study.pipeline.reading import metric_config

READINGS: tuple[str, ...] = ("ours", "author_code", "paper_fit")  # sources come first: the default first


def computation(reading: str, condition: str, regime: str) -> dict[str, Any]:
    """What a job computes: its resolved config less the reading's name, its metric with the
    reading's options applied (inside `hydra_session`)."""
    cfg = composed([f"reading={reading}", f"metric={condition}", f"regime={regime}", "seed=0"])
    cfg.metric = metric_config(cfg.metric, cfg.reading, DETECTORS)
    plain = OmegaConf.to_container(cfg, resolve=True)
    plain.pop("reading")
    return plain


@cache
def job_sources(
    readings: Sequence[str] = READINGS, conditions: Sequence[str] = PAPER_CONDITIONS
) -> dict[tuple[str, str], str]:
    """(reading, condition) -> the first reading whose job computes the same, in every paper regime."""
    with hydra_session():
        done = {(r, c, g): computation(r, c, g) for r in readings for c in conditions for g in PAPER_REGIMES}
    return {
        (r, c): next(s for s in readings if all(done[s, c, g] == done[r, c, g] for g in PAPER_REGIMES))
        for r in readings
        for c in conditions
    }


def sweeps(sources: dict[tuple[str, str], str]) -> list[tuple[tuple[str, ...], tuple[str, ...]]]:
    """The jobs that are their own source as (readings, conditions) products, one sweep each."""
    owners: dict[str, list[str]] = {}
    for (reading, condition), source in sources.items():
        if source == reading:
            owners.setdefault(condition, []).append(reading)
    groups: dict[tuple[str, ...], list[str]] = {}
    for condition, readings in owners.items():
        groups.setdefault(tuple(readings), []).append(condition)
    return [(readings, tuple(conditions)) for readings, conditions in groups.items()]


SOURCES_FILE = "job_sources.csv"  # under <outputs>/fit/, beside the fit's tables


def sources_table(sources: dict[tuple[str, str], str]) -> pd.DataFrame:
    rows = [{"reading": r, "condition": c, "source": s} for (r, c), s in sources.items()]
    return pd.DataFrame(rows, columns=["reading", "condition", "source"])


@one_line_errors("study.fit.shared")
def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m study.fit.shared", description=__doc__.split("\n\n")[0])
    parser.add_argument("--outputs", type=Path, help="write <outputs>/fit/job_sources.csv for the claims map")
    args = parser.parse_args(argv)
    sources = job_sources()
    if args.outputs is not None:
        folder = args.outputs / "fit"
        folder.mkdir(parents=True, exist_ok=True)
        atomic.write_text(folder / SOURCES_FILE, sources_table(sources).to_csv(index=False))
    for readings, conditions in sweeps(sources):
        print(f"reading={','.join(readings)} metric={','.join(conditions)}")


if __name__ == "__main__":
    main()
