"""The output layout: every path under an outputs folder, owned here and nowhere else.

<outputs>/runs/<scale>/<regime>/<metric>/[<variant>/]seed=<seed>/   one job's folder
    result.json  scores.csv  policy.pt  recording.rrd  config.yaml  (failure.json, traceback.txt)
    .lock  (held by the process running the job: study.pipeline.lock)
<outputs>/results.parquet, results.csv                         every finished job, one row each
<outputs>/cache/datasets/                                      contaminated pools, keyed by hash
<outputs>/figures/                                             the notebooks' figures
<outputs>/paper/                                               the book (Sphinx, myst-nb):
    source/  executed notebooks + landing page    html/index.html  the site    jupyter_execute/  scratch
<outputs>/scorecard/<metric>/                                  a metric beside the study's (report.scorecard):
    scorecard.md  study.csv  audit.csv
<outputs>/validate/                                            the instrument check (study.validate):
    runs/..., cache/datasets/, instrument.parquet/.csv, jobs.parquet/.csv, expert.parquet/.csv
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

RUNS = "runs"
RESULT = "result.json"
FAILURE = "failure.json"
TRACEBACK = "traceback.txt"
SCORES = "scores.csv"
EXAMPLES = "examples.npz"  # one demo of each kind of the job's pool, for the report pages
POLICY = "policy.pt"
RECORDING = "recording.rrd"
CONFIG = "config.yaml"
LOCK = ".lock"
RESULTS_TABLE = "results"  # .parquet and .csv
JOB_MARKERS = (RESULT, FAILURE, CONFIG)  # a folder holding one of these is a job's


def runs_dir(outputs: Path) -> Path:
    return Path(outputs) / RUNS


def job_dir(outputs: Path, scale: str, regime: str, metric: str, seed: int, variant: str = "") -> Path:
    """A job's folder: readable, and different for any two jobs whose results can differ."""
    base = runs_dir(outputs) / scale / regime / metric
    return (base / variant if variant else base) / f"seed={seed}"


def job_folders(outputs: Path) -> Iterator[Path]:
    """Every job folder under `outputs` (finished, failed or started), in path order."""
    runs = runs_dir(outputs)
    found = {p.parent for marker in JOB_MARKERS for p in runs.rglob(marker)} if runs.is_dir() else set()
    yield from sorted(found)


def results_path(outputs: Path, suffix: str = ".parquet") -> Path:
    return Path(outputs) / f"{RESULTS_TABLE}{suffix}"


def cache_dir(outputs: Path) -> Path:
    return Path(outputs) / "cache" / "datasets"


def figures_dir(outputs: Path) -> Path:
    return Path(outputs) / "figures"


def paper_dir(outputs: Path) -> Path:
    return Path(outputs) / "paper"


def scorecard_dir(outputs: Path, metric: str) -> Path:
    """One metric's scorecard: its numbers beside the study's metrics."""
    return Path(outputs) / "scorecard" / metric


def validate_dir(outputs: Path) -> Path:
    """The instrument check's own outputs folder, laid out like a sweep's."""
    return Path(outputs) / "validate"


def book_source_dir(outputs: Path) -> Path:
    """The executed notebooks and the generated landing page: what Sphinx reads."""
    return paper_dir(outputs) / "source"


def book_html_dir(outputs: Path) -> Path:
    """The built site (myst-nb puts its scratch `jupyter_execute/` beside it)."""
    return paper_dir(outputs) / "html"


def book_index(outputs: Path) -> Path:
    return book_html_dir(outputs) / "index.html"


# --- dataset audits and exports (`python -m study.audit`, `python -m study.export`) ---
# <outputs>/audit/<dataset>/<metric>/   scores.csv  keep.txt  audit.json  recording.rrd  config.yaml
#                                       drop_episodes.json (LeRobot)
# <outputs>/audit/<dataset>/all/        scores.csv (a column per metric)  correlations.csv  audit.json ...
# <outputs>/audit/<dataset>/curated.hdf5   the robomimic copy: one per audited file, one mask per metric
# <outputs>/export/<regime>-seed<seed>-n<pool>[-<variant>]/  <pool>_lerobot/  <pool>_robomimic.hdf5 labels.csv
#     <variant>: the pool's physics and defects unlike the defaults' (study.pipeline.variant.POOL_SECTIONS)
AUDIT, EXPORT = "audit", "export"
KEEP_LIST = "keep.txt"
DROP_LIST = "drop_episodes.json"
AUDIT_RESULT = "audit.json"
CURATED = "curated.hdf5"
RANK_CORRELATIONS = "correlations.csv"


def audit_dataset_dir(outputs: Path, dataset: str) -> Path:
    """Every audit of one dataset: a folder per metric, its sweep's multirun.yaml, the curated copy."""
    return Path(outputs) / AUDIT / dataset


def audit_dir(outputs: Path, dataset: str, metric: str) -> Path:
    return audit_dataset_dir(outputs, dataset) / metric


def curated_copy(outputs: Path, dataset: str) -> Path:
    return audit_dataset_dir(outputs, dataset) / CURATED


def pool_name(regime: str, seed: int, pool_size: int) -> str:
    return f"{regime}-seed{seed}-n{pool_size}"


def export_dir(outputs: Path, pool: str, variant: str = "") -> Path:
    """One exported pool's folder; a pool of non-default physics or defects has its variant appended
    (`subtle-seed42-n400-sim=compliant`), a sibling of the default's, never inside it."""
    return Path(outputs) / EXPORT / (f"{pool}-{variant}" if variant else pool)
