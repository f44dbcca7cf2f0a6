"""A job is finished only if its folder holds a whole result of that very job: anything else is named
(folder and what is wrong), redone on resume and left out of the table; a job commits its result only
holding its folder's lock and on the code it started with."""

from __future__ import annotations

import fcntl
import inspect
import json
import math
import os
import shutil
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from study import provenance
from study.pipeline import aggregate, fingerprint, integrity, layout, lock
from study.pipeline import run as pipeline_run
from study.pipeline.result import CorruptResult, JobResult
from tests.conftest import run_main

SWEEP = ("-m", "metric=none,oracle", "stage=detect", "scale=smoke", "rerun=off")


def _job(outputs: Path, metric: str) -> Path:
    return layout.job_dir(outputs, "smoke", "subtle", metric, 42, "stage=detect")


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two finished detect jobs (seconds), copied by each test that tampers with one."""
    out = tmp_path_factory.mktemp("pristine")
    from tests.conftest import run_captured

    done = run_captured(pipeline_run.main, *SWEEP, f"paths.outputs={out}")
    assert done.returncode == 0, done.stderr[-2000:]
    return out


@pytest.fixture
def outputs(pristine: Path, tmp_path: Path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(pristine, out, ignore=shutil.ignore_patterns(".lock"))
    return out


def _edit_result(folder: Path, **changes: object) -> None:
    path = folder / layout.RESULT
    path.write_text(json.dumps(json.loads(path.read_text()) | changes))


def _truncate_scores(folder: Path) -> None:
    lines = (folder / layout.SCORES).read_text().splitlines(keepends=True)
    (folder / layout.SCORES).write_text("".join(lines[: len(lines) // 2]))


TAMPERING: dict[str, tuple[Callable[[Path], None], str]] = {
    "auroc above 1": (lambda f: _edit_result(f, auroc=1.7), "auroc=1.7 is neither null nor in [0, 1]"),
    "negative count": (lambda f: _edit_result(f, n_kept=-1), "n_kept=-1 is not a count >= 0"),
    "NaN time": (lambda f: _edit_result(f, total_seconds=math.nan), "total_seconds=nan is not a finite time"),
    "share above 1": (
        lambda f: _edit_result(f, kept_defect_share=1.5),
        "kept_defect_share=1.5 is not a share in [0, 1]",
    ),
    "scores.csv missing": (lambda f: (f / layout.SCORES).unlink(), "scores.csv is missing or unreadable"),
    "scores.csv cut short": (_truncate_scores, "scores.csv has"),
    "config.yaml unreadable": (
        lambda f: (f / layout.CONFIG).write_text("seed: [unclosed\n"),
        "config.yaml is missing or unreadable",
    ),
    "config.yaml of another job": (
        lambda f: (f / layout.CONFIG).write_text(
            (f / layout.CONFIG).read_text().replace("seed: 42", "seed: 7")
        ),
        "config.yaml is of another job than result.json (seed=7)",
    ),
}


@pytest.mark.parametrize("case", list(TAMPERING), ids=list(TAMPERING))
def test_a_result_that_is_not_whole_is_named_redone_and_kept_out_of_the_table(
    case: str, outputs: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    tamper, named = TAMPERING[case]
    folder = _job(outputs, "oracle")
    tamper(folder)

    table, problems = aggregate.collect(outputs)
    assert list(table["metric"]) == ["none"]
    (problem,) = problems
    assert problem["path"] == str(folder) and problem["status"] == "corrupt" and named in problem["error"]

    again = run_main(pipeline_run.main, *SWEEP, f"paths.outputs={outputs}", capture=capsys)
    log = again.stdout + again.stderr
    assert again.returncode == 0, log
    assert f"subtle/oracle/seed=42: redone: {folder} is not a whole result of its job" in log and named in log
    assert "subtle/none/seed=42: already finished with this config, skipped" in log
    assert integrity.whole_result(folder).auroc == 1.0
    assert sorted(pd.read_parquet(layout.results_path(outputs))["metric"]) == ["none", "oracle"]


def test_a_result_copied_from_another_jobs_folder_is_not_that_folders_result(outputs: Path) -> None:
    """Two rows for one job (and none for the other) would corrupt every mean over seeds."""
    shutil.copy(_job(outputs, "oracle") / layout.RESULT, _job(outputs, "none") / layout.RESULT)
    table, problems = aggregate.collect(outputs)
    assert list(table["metric"]) == ["oracle"]
    (problem,) = problems
    assert problem["path"] == str(_job(outputs, "none"))
    assert "it records the job runs/smoke/subtle/oracle/stage=detect/seed=42" in problem["error"]


def _record(**changes: object) -> JobResult:
    names = {"regime": "subtle", "metric": "knn", "scale": "smoke", "variant": "", "config_hash": "h"}
    good = JobResult(
        **names,
        seed=1,
        n_train_demos=2,
        n_kept=3,
        pool_size=4,
        keep_fraction=0.5,
        train_defect_share=0.5,
        kept_defect_share=0.5,
        auroc=0.5,
        auroc_by_defect={"tremor": 0.5},
        score_seconds=1.0,
        total_seconds=2.0,
        stage="detect",
    )
    return replace(good, **changes)


@pytest.mark.parametrize(
    ("changes", "named"),
    [
        ({"auroc": -0.1}, "auroc=-0.1"),
        ({"auroc": math.inf}, "auroc=inf"),
        ({"success_rate": 1.01}, "success_rate=1.01"),
        ({"auroc_by_defect": {"tremor": 2.0}}, "auroc_by_defect.tremor=2.0"),
        ({"failure_modes": {"dropped": -0.5}}, "failure_modes.dropped=-0.5"),
        ({"pool_size": -4}, "pool_size=-4"),
        ({"n_kept": 5}, "n_kept=5 <= pool_size=4 does not hold"),
        ({"keep_fraction": 0.0}, "keep_fraction=0.0"),
        ({"stage": "full"}, "success_rate is null"),
        ({"train_seconds": -1.0}, "train_seconds=-1.0"),
    ],
)
def test_each_value_out_of_range_is_named(changes: dict, named: str) -> None:
    assert integrity.value_problems(_record()) == []
    assert any(named in p for p in integrity.value_problems(_record(**changes)))


def test_a_share_of_nothing_may_be_nan_and_a_null_auroc_is_allowed() -> None:
    """A metric that detects nothing (`none`) records a null AUROC; a share over no demos is NaN."""
    empty = _record(n_train_demos=0, n_kept=0, train_defect_share=math.nan, kept_defect_share=math.nan)
    assert integrity.value_problems(replace(empty, auroc=None)) == []
    assert integrity.value_problems(_record(train_defect_share=math.nan)) != []


def test_a_result_whose_code_changed_while_it_ran_is_not_committed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Someone edits study/pipeline/job.py while the job trains: its numbers are of neither version."""
    source, edited = inspect.getsource, {"now": False}

    def getsource(obj: object) -> str:
        extra = "\n# edited" if edited["now"] and getattr(obj, "__name__", "") == "study.pipeline.job" else ""
        return source(obj) + extra

    real_train = pipeline_run.train_group

    def train_then_edit(jobs: list) -> list:
        edited["now"] = True
        return real_train(jobs)

    monkeypatch.setattr(inspect, "getsource", getsource)
    monkeypatch.setattr(pipeline_run, "train_group", train_then_edit)
    provenance.code_digest.cache_clear()
    done = run_main(pipeline_run.main, *SWEEP[2:], "metric=none", f"paths.outputs={tmp_path}", capture=capsys)
    provenance.code_digest.cache_clear()
    folder = layout.job_dir(tmp_path, "smoke", "subtle", "none", 42, "stage=detect")
    assert done.returncode != 0
    assert not (folder / layout.RESULT).exists()
    failure = json.loads((folder / layout.FAILURE).read_text())
    assert "code changed on disk while this job ran" in failure["error"]
    assert "run the same command again" in failure["error"]


def test_a_job_commits_only_while_it_holds_its_folders_lock(tmp_path: Path) -> None:
    spec = SimpleNamespace(out_dir=tmp_path, config_hash="h")
    with pytest.raises(RuntimeError, match="no longer holds .lock; result not written"):
        fingerprint.check_commit(None, spec)  # type: ignore[arg-type]  # the lock is checked first


def test_a_rejected_job_writes_nothing_into_a_folder_another_process_holds(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = ("-m", "metric=none", "+policy.lrr=1", "scale=smoke", "rerun=off", f"paths.outputs={tmp_path}")
    assert run_main(pipeline_run.main, *bad, capture=capsys).returncode != 0
    (failure,) = tmp_path.rglob(layout.FAILURE)
    failure.unlink()
    fd = os.open(failure.parent / layout.LOCK, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as the sweep running this job would
    try:
        again = run_main(pipeline_run.main, *bad, capture=capsys)  # the holder records the rejection
        assert "config rejected" in again.stdout + again.stderr
        assert not failure.exists()
    finally:
        os.close(fd)
    assert not lock.held(failure.parent)


def test_every_real_finished_record_passes(outputs: Path) -> None:
    for metric in ("none", "oracle"):
        result = integrity.whole_result(_job(outputs, metric))
        assert integrity.job_problems(_job(outputs, metric), result) == []
        assert asdict(result)["status"] == "ok"
    with pytest.raises(CorruptResult, match="rerun its job"):
        _edit_result(_job(outputs, "none"), seed=-3)
        integrity.whole_result(_job(outputs, "none"))
