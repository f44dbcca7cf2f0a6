"""Loading a sweep's saved outputs: the results table, which jobs are missing, per-job files.

Nothing here simulates or trains; it reads what `study.pipeline` wrote, where
`study.pipeline.layout` says it is.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd

from study.data.defects import PAPER_REGIMES
from study.data.demos import DefectLabel, Demo
from study.data.examples import read_examples
from study.metrics import DETECTORS, NO_CURATION, ORACLE, PAPER_DETECTORS
from study.pipeline import layout

REGIMES: tuple[str, ...] = tuple(PAPER_REGIMES)
OUTPUTS_ENV = "DEMO_AUDIT_OUTPUTS"
KEYS = ["regime", "metric", "seed"]


def resolve_outputs(default: str | Path) -> Path:
    """The outputs folder to report on: $DEMO_AUDIT_OUTPUTS wins over the notebook's parameter."""
    return Path(os.environ.get(OUTPUTS_ENV) or default).expanduser().resolve()


def _saved_table(outputs: Path) -> tuple[Path, pd.DataFrame] | None:
    """(path, table) of results.parquet, else results.csv; None if neither was written."""
    for suffix, reader in ((".parquet", pd.read_parquet), (".csv", pd.read_csv)):
        path = layout.results_path(outputs, suffix)
        if path.exists():
            return path, reader(path)
    return None


def _mtime_ns(path: Path) -> int | None:
    try:
        return path.stat().st_mtime_ns
    except OSError:  # removed since it was listed: a job being redone
        return None


def staleness(outputs: Path, path: Path, table: pd.DataFrame) -> str | None:
    """Why the saved table `path` does not describe the job folders of `outputs`, or None: a job's
    result.json written after it, or a row naming a job whose folder no longer holds a result.
    A table without any runs folder beside it (copied apart from its sweep) is all there is: None."""
    written, runs = _mtime_ns(path) or 0, layout.runs_dir(outputs)
    if not runs.is_dir():
        return None
    times = {r.parent: _mtime_ns(r) or 0 for r in runs.rglob(layout.RESULT)}
    newer = sorted((job for job, time in times.items() if time > written), key=times.__getitem__)
    if newer:
        return f"{len(newer)} job(s) finished after it was written, the last {newer[-1]}"
    rows = table["path"].dropna().astype(str) if "path" in table else pd.Series(dtype=str)
    gone = [Path(outputs) / row for row in rows if not (Path(outputs) / row / layout.RESULT).exists()]
    if gone:
        return f"it names {len(gone)} job(s) whose folder holds no result now, e.g. {gone[0]}"
    return None


def stale_note(outputs: Path) -> str | None:
    """One line for a report's user where the saved table is stale (what the report reads instead and
    the command that rewrites it), or None."""
    saved = _saved_table(Path(outputs))
    reason = staleness(Path(outputs), *saved) if saved is not None else None
    if reason is None:
        return None
    return (
        f"note: {saved[0]} is stale ({reason}); read from the job folders instead. "
        f"`python -m study.aggregate --outputs {outputs}` rewrites it"
    )


def results_table(outputs: Path) -> pd.DataFrame | None:
    """The results table of `outputs`: the saved one, or the job folders collected afresh where it is
    missing or stale (`staleness`), so a report never shows a job that is gone or misses one that
    finished. None where there is neither a table nor a runs folder."""
    outputs = Path(outputs)
    saved = _saved_table(outputs)
    if saved is not None and staleness(outputs, *saved) is None:
        return saved[1]
    if not layout.runs_dir(outputs).is_dir():
        return None
    from study.pipeline.aggregate import collect  # reads saved result.json files only

    return collect(outputs)[0]


def load_results(outputs: Path, scale: str | None = None, variant: str | None = "") -> pd.DataFrame:
    """Finished jobs of one (scale, variant) of a sweep: results.parquet, results.csv or the job folders.

    `variant` "" is the default testbed and learner, None keeps every variant; `scale` None picks
    `paper` if the folder holds it, else the scale with the most jobs. Always returns a frame with at
    least the key columns, `auroc` and `success`, so an empty or partial sweep never raises downstream.
    """
    outputs = Path(outputs)
    table = results_table(outputs)
    if table is None:
        table = pd.DataFrame()
    for column in ["regime", "metric", "scale", "status", "variant"]:
        if column not in table:
            table[column] = pd.Series(dtype=object)
    table["variant"] = table["variant"].fillna("")
    if variant is not None:
        table = table[table["variant"] == variant]
    scale = scale if scale is not None else _main_scale(table["scale"].dropna())
    if scale is not None:
        table = table[table["scale"] == scale]
    for column in ["seed", "auroc", "success_rate"]:
        if column not in table:
            table[column] = pd.Series(dtype=float)
    table = table[table["status"].isna() | (table["status"] == "ok")].copy()
    table["seed"] = pd.to_numeric(table["seed"], errors="coerce").astype("Int64")
    table["auroc"] = pd.to_numeric(table["auroc"], errors="coerce")
    table["success"] = 100.0 * pd.to_numeric(table["success_rate"], errors="coerce")
    if "success_rate_large" in table:  # the large evaluation set (docs/decisions.md), where the jobs have it
        table["success_large"] = 100.0 * pd.to_numeric(table["success_rate_large"], errors="coerce")
    return table.reset_index(drop=True)


def paper_grid(results: pd.DataFrame) -> pd.DataFrame:
    """The rows of the paper's two regimes at full stage: what the paper's chapters report on.
    A dose sweep's single-injector regimes and a severity sweep's detect-only jobs are left out."""
    full = results["stage"].fillna("full") == "full" if "stage" in results else True
    return results[results["regime"].isin(REGIMES) & full].reset_index(drop=True)


def success_column(results: pd.DataFrame) -> str:
    """The large evaluation set's success in percent where the sweep has it, else the protocol's 50."""
    for column in ("success_large", "success"):
        if column in results and results[column].notna().any():
            return column
    return "success"


def with_success(results: pd.DataFrame) -> pd.DataFrame:
    """The table with `success` in percent, for tables that did not come through `load_results`."""
    if "success" in results or "success_rate" not in results:
        return results
    return results.assign(success=100.0 * pd.to_numeric(results["success_rate"], errors="coerce"))


def _main_scale(scales: pd.Series) -> str | None:
    if scales.empty:
        return None
    return "paper" if (scales == "paper").any() else str(scales.value_counts().index[0])


def seeds_of(results: pd.DataFrame) -> list[int]:
    """Seeds that appear anywhere in the table, sorted."""
    return sorted(int(s) for s in results["seed"].dropna().unique())


def reported_detectors(results: pd.DataFrame) -> tuple[str, ...]:
    """The paper's seven detectors always, then each other registered one the sweep ran, in registry order.

    A paper-grid sweep thus reports exactly the paper's rows; a sweep that also ran the
    policy-aware experiment reports those metrics beside them.
    """
    ran = set(results["metric"].dropna()) if "metric" in results else set()
    return PAPER_DETECTORS + tuple(m for m in DETECTORS if m not in PAPER_DETECTORS and m in ran)


def reported_conditions(results: pd.DataFrame) -> tuple[str, ...]:
    """`reported_detectors` plus the two references, oracle and no curation."""
    return (*reported_detectors(results), ORACLE, NO_CURATION)


def expected_grid(results: pd.DataFrame) -> pd.DataFrame:
    """All (regime, metric, seed) a complete sweep would hold: both regimes x the reported conditions
    (the paper's nine, and any other metric the sweep ran) x the seeds present."""
    rows = [(r, m, s) for r in REGIMES for m in reported_conditions(results) for s in seeds_of(results)]
    return pd.DataFrame(rows, columns=KEYS)


def _failed_jobs(outputs: Path) -> set[tuple[str, str, float]]:
    """(regime, metric, seed) of every job folder holding a failure record."""
    keys = set()
    for folder in layout.job_folders(outputs):
        try:
            failure = json.loads((folder / layout.FAILURE).read_text())
            keys.add((failure["regime"], failure["metric"], float(failure["seed"])))
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return keys


def missing_jobs(results: pd.DataFrame, outputs: Path | None = None) -> pd.DataFrame:
    """Jobs of the expected grid without a finished row; status 'failed' if a failure.json exists."""
    have = set(zip(results["regime"], results["metric"], results["seed"].astype(float), strict=True))
    failed = _failed_jobs(outputs) if outputs is not None else set()
    rows = []
    for r, m, s in expected_grid(results).itertuples(index=False):
        if (r, m, float(s)) in have:
            continue
        rows.append((r, m, s, "failed" if (r, m, float(s)) in failed else "missing"))
    return pd.DataFrame(rows, columns=[*KEYS, "status"])


def missing_note(results: pd.DataFrame, outputs: Path | None = None) -> str:
    """One markdown paragraph saying what the sweep holds and which jobs are missing."""
    if results.empty:
        return f"**No finished jobs** found in `{outputs}`: every table below is empty."
    seeds = seeds_of(results)
    scales = ", ".join(sorted(str(s) for s in results["scale"].dropna().unique())) or "unknown"
    head = f"{len(results)} finished jobs, scale `{scales}`, seeds {seeds}."
    missing = missing_jobs(results, outputs)
    if missing.empty:
        n_conditions = len(reported_conditions(results))
        return (
            head + f" The grid ({len(REGIMES)} regimes x {n_conditions} metrics x these seeds) is complete."
        )
    listed = ", ".join(f"{r}/{m}/seed={s} ({st})" for r, m, s, st in missing.itertuples(index=False))
    return head + f" **{len(missing)} job(s) missing** — the report covers what is there: {listed}."


def prepare_sweep(outputs: Path) -> tuple[str | None, list[str]]:
    """(error, notes) before a book is built on `outputs`: an error where it holds no finished job;
    notes where its saved table was stale (rewritten here, as `python -m study.aggregate` would, so
    every chapter reads the same fresh table) and where jobs of the paper grid are missing."""
    notes = []
    if (note := stale_note(outputs)) is not None:
        from study.pipeline.aggregate import aggregate

        aggregate(Path(outputs))
        notes.append(note.replace("read from the job folders instead", "rewritten from the job folders"))
    table = results_table(outputs)
    if table is None or table.empty:
        return (
            f"no finished jobs under {layout.runs_dir(outputs)}: run a sweep into it first, e.g. "
            f"`python -m study.run -m +experiment=paper paths.outputs={outputs}`"
        ), notes
    grid = paper_grid(load_results(outputs))
    missing = missing_jobs(grid, outputs) if not grid.empty else pd.DataFrame()
    if not missing.empty:
        listed = ", ".join(f"{r}/{m}/seed={s} ({st})" for r, m, s, st in missing.itertuples(index=False))
        notes.append(f"note: {len(missing)} job(s) of the paper grid missing: {listed}")
    return None, notes


def run_info(outputs: Path, results: pd.DataFrame) -> dict[str, object]:
    """Scale, seeds and sizes of the sweep, read from its result table and one result.json."""
    info: dict[str, object] = {
        "scale": sorted(results["scale"].dropna().unique().tolist()),
        "seeds": seeds_of(results),
        "jobs": len(results),
    }
    for column in ("pool_size", "n_train_demos", "n_rollouts", "keep_fraction"):
        if column in results and results[column].notna().any():
            info[column] = sorted(results[column].dropna().unique().tolist())
    if "path" in results and len(results):
        result = Path(outputs) / str(results["path"].iloc[0]) / layout.RESULT
        if result.exists():
            info["example_job"] = json.loads(result.read_text()).get("config_hash")
    return info


def load_scores(
    outputs: Path, results: pd.DataFrame, regime: str, metric: str, seed: int
) -> pd.DataFrame | None:
    """The per-demo scores.csv of the job (regime, metric, seed) in `results`, or None if it has none."""
    rows = results[(results["regime"] == regime) & (results["metric"] == metric) & (results["seed"] == seed)]
    if rows.empty or "path" not in rows:
        return None
    path = Path(outputs) / str(rows["path"].iloc[0]) / layout.SCORES
    return pd.read_csv(path) if path.exists() else None


def _job_folders(outputs: Path, results: pd.DataFrame, regime: str, seed: int | None) -> list[Path]:
    """The folders of `regime`'s finished jobs in `results` (of `seed` if given), by seed."""
    if "path" not in results:
        return []
    rows = results[results["regime"] == regime]
    if seed is not None:
        rows = rows[rows["seed"] == seed]
    return [Path(outputs) / str(p) for p in rows.sort_values("seed")["path"].dropna()]


def job_examples(
    outputs: Path, results: pd.DataFrame, regime: str, seed: int | None = None
) -> list[tuple[Demo, DefectLabel]] | None:
    """One demo of each kind of the pool a finished job of `regime` scored (clean first), as the job
    saved them (`examples.npz`), or None if no job of it saved any."""
    for job in _job_folders(outputs, results, regime, seed):
        if (job / layout.EXAMPLES).exists():
            return read_examples(job / layout.EXAMPLES)
    return None


def pool_composition(outputs: Path, results: pd.DataFrame, regime: str) -> pd.Series | None:
    """How many demos of each kind the pool of a finished job of `regime` holds (its scores.csv)."""
    for job in _job_folders(outputs, results, regime, None):
        if (job / layout.SCORES).exists():
            return pd.read_csv(job / layout.SCORES)["defect"].value_counts()
    return None


def open_sweep(default: str | Path) -> tuple[Path, pd.DataFrame]:
    """Every chapter's first cell in one call: the plot theme, the outputs folder ($DEMO_AUDIT_OUTPUTS
    wins), its results, and a note saying which jobs of the grid are missing."""
    import seaborn as sns
    from IPython.display import Markdown, display

    sns.set_theme(style="whitegrid", context="notebook")
    outputs = resolve_outputs(default)
    results = paper_grid(load_results(outputs))
    display(Markdown(missing_note(results, outputs)))
    return outputs, results
