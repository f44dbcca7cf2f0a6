"""Reports check the table they read against the job folders: a results.parquet older than a finished
job, or naming a job whose folder is gone, is read afresh from the folders (the book rewrites it), with
a note naming the command that rewrites it; the book refuses an outputs folder with no job, and names
the missing jobs of a partial grid."""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from study.pipeline import layout
from study.pipeline import run as pipeline_run
from study.pipeline.aggregate import aggregate
from study.report import book, headline, scorecard
from study.report.results import load_results, stale_note
from tests.conftest import run_captured

METRICS = ("knn", "oracle", "none")


def _job(outputs: Path, metric: str) -> Path:
    return layout.job_dir(outputs, "smoke", "subtle", metric, 42)


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three finished smoke jobs and their table (about 20 s), copied by each test."""
    out = tmp_path_factory.mktemp("sweep")
    done = run_captured(pipeline_run.main, "-m", f"metric={','.join(METRICS)}", "scale=smoke", "rerun=off",
                        f"paths.outputs={out}")  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    return out


@pytest.fixture
def outputs(sweep: Path, tmp_path: Path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(sweep, out, ignore=shutil.ignore_patterns(".lock"))  # copy2: the times stay
    return out


def _finished_after_the_table(outputs: Path, metric: str) -> None:
    """The table is rewritten without `metric`'s job, which then finishes (again): it is older."""
    result = _job(outputs, metric) / layout.RESULT
    text = result.read_text()
    result.unlink()
    aggregate(outputs)
    result.write_text(text)
    for suffix in (".parquet", ".csv"):  # a second older, whatever the file system's clock resolution
        os.utime(layout.results_path(outputs, suffix), ns=(result.stat().st_mtime_ns - 10**9,) * 2)


def _metrics(table: pd.DataFrame) -> list[str]:
    return sorted(table["metric"])


def test_a_table_older_than_a_finished_job_is_read_afresh(outputs: Path) -> None:
    _finished_after_the_table(outputs, "oracle")
    assert "oracle" not in set(pd.read_parquet(layout.results_path(outputs))["metric"])
    assert _metrics(load_results(outputs)) == sorted(METRICS)
    note = stale_note(outputs)
    assert (
        note is not None
        and f"job(s) finished after it was written, the last {_job(outputs, 'oracle')}" in note
    )
    assert f"python -m study.aggregate --outputs {outputs}" in note


def test_a_table_naming_a_job_whose_folder_is_gone_is_read_afresh(outputs: Path) -> None:
    shutil.rmtree(_job(outputs, "oracle"))
    assert _metrics(load_results(outputs)) == ["knn", "none"]
    note = stale_note(outputs)
    assert note is not None and "whose folder holds no result now" in note


def test_a_fresh_table_is_read_as_it_is(outputs: Path) -> None:
    assert stale_note(outputs) is None and _metrics(load_results(outputs)) == sorted(METRICS)


def test_the_scorecard_reads_a_job_its_table_lacks_and_says_so(
    outputs: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _finished_after_the_table(outputs, "knn")  # the table holds no knn job: the scorecard refused it
    assert scorecard.main(["--metric", "knn", "--outputs", str(outputs), "--n-boot", "200"]) == 0
    out = capsys.readouterr()
    assert "scorecard: note:" in out.err and "python -m study.aggregate --outputs" in out.err
    assert "| **kNN** |" in out.out


def test_the_headline_never_reports_jobs_whose_folders_are_gone(
    outputs: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    readme = outputs / "README.md"
    readme.write_text(headline.START + "\nold\n" + headline.END + "\n")
    for metric in METRICS:
        shutil.rmtree(_job(outputs, metric))
    assert headline.main(["--outputs", str(outputs), "--readme", str(readme), "--allow-smoke"]) == 2
    err = capsys.readouterr().err
    assert "whose folder holds no result now" in err and "no finished jobs" in err
    assert "old" in readme.read_text()


@pytest.fixture
def no_notebooks(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The book's checks, without executing a notebook (minutes): its steps are recorded instead."""
    steps: list[str] = []

    def run_notebooks(*args: object, **kwargs: object) -> list:
        steps.append("notebooks")
        return []

    built = SimpleNamespace(warnings=[], seconds=0.0, index="index.html")
    monkeypatch.setattr(book, "run_notebooks", run_notebooks)
    monkeypatch.setattr(book, "build_book", lambda outputs, chapters: built)
    return steps


def test_the_book_refuses_an_outputs_folder_without_jobs(
    tmp_path: Path, no_notebooks: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert book.main(["--outputs", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"no finished jobs under {tmp_path / 'runs'}" in err and "python -m study.run -m" in err
    assert no_notebooks == []


def test_the_book_names_the_missing_jobs_of_a_partial_grid(
    outputs: Path, no_notebooks: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert book.main(["--outputs", str(outputs)]) == 0
    out = capsys.readouterr().out
    assert "job(s) of the paper grid missing" in out
    assert "structural/knn/seed=42 (missing)" in out and "subtle/iforest/seed=42 (missing)" in out
    assert "subtle/knn/seed=42" not in out and no_notebooks == ["notebooks"]


def test_the_book_rewrites_a_stale_table_before_any_chapter_reads_it(
    outputs: Path, no_notebooks: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    _finished_after_the_table(outputs, "oracle")
    assert book.main(["--outputs", str(outputs)]) == 0
    assert "rewritten from the job folders" in capsys.readouterr().out
    assert stale_note(outputs) is None
    assert _metrics(pd.read_parquet(layout.results_path(outputs))) == sorted(METRICS)
