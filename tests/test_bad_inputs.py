"""The run command's bad inputs, tried as a new user would: each fails clearly, early, and leaves
nothing half-done."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import pandas as pd
import pytest

from study.pipeline import layout, lock
from study.pipeline.config import PROJECT_ROOT
from study.pipeline.result import CorruptResult, JobResult
from study.pipeline.run import main
from tests.conftest import ENV, cli, run_main

SMOKE = ("scale=smoke", "rerun=off")


# ------------------------------------------------------------ a result.json of the wrong types


def _record(**changes: object) -> dict[str, object]:
    """A complete result record, as JSON values, with `changes` applied."""
    counts = dict.fromkeys(["seed", "n_train_demos", "n_kept", "pool_size"], 1)
    shares = dict.fromkeys(["keep_fraction", "train_defect_share", "kept_defect_share"], 0.5)
    names = {"regime": "subtle", "metric": "knn", "scale": "smoke", "variant": "", "config_hash": "h"}
    good = JobResult(
        **counts,
        **shares,
        **names,
        auroc=0.5,
        auroc_by_defect={"tremor": 0.5},
        score_seconds=1.0,
        total_seconds=2.0,
    )
    return json.loads(json.dumps(asdict(good))) | changes


@pytest.mark.parametrize(
    ("changes", "named"),
    [
        ({"auroc": "abc"}, "auroc='abc'"),
        ({"success_rate": "x"}, "success_rate='x'"),
        ({"seed": True}, "seed=True"),
        ({"auroc_by_defect": {"tremor": "high"}}, "auroc_by_defect"),
        ({"rollout_success": [1, 0]}, "rollout_success"),
    ],
)
def test_a_result_of_the_wrong_types_is_not_a_result(tmp_path: Path, changes: dict, named: str) -> None:
    path = tmp_path / layout.RESULT
    path.write_text(json.dumps(_record()))
    assert JobResult.load(path).metric == "knn"
    path.write_text(json.dumps(_record(**changes)))
    with pytest.raises(CorruptResult, match=named) as err:
        JobResult.load(path)
    assert str(path) in str(err.value)


def test_a_result_missing_a_required_key_is_not_a_result(tmp_path: Path) -> None:
    record = _record()
    del record["auroc"]
    path = tmp_path / layout.RESULT
    path.write_text(json.dumps(record))
    with pytest.raises(CorruptResult, match="auroc"):
        JobResult.load(path)


def test_a_result_of_the_wrong_types_is_redone_and_never_leaves_the_table_stale(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = ["-m", "metric=none,oracle", *SMOKE, f"paths.outputs={tmp_path}"]
    assert run_main(main, *sweep, capture=capsys).returncode == 0  # the finished sweep; then as a user would
    tampered = layout.job_dir(tmp_path, "smoke", "subtle", "oracle", 42) / layout.RESULT
    tampered.write_text(json.dumps(json.loads(tampered.read_text()) | {"success_rate": "x"}))
    table = layout.results_path(tmp_path)
    before = table.stat().st_mtime_ns

    aggregated = cli("study.aggregate", "--outputs", str(tmp_path))
    log = aggregated.stdout + aggregated.stderr
    assert aggregated.returncode == 0, log
    assert "corrupt" in log and str(tampered) in log and "success_rate='x'" in log
    assert table.stat().st_mtime_ns != before, "a fresh table, not the stale one"
    assert list(pd.read_parquet(table)["metric"]) == ["none"]

    redo = cli("study.run", *sweep)  # the resume check takes it for unfinished and computes it again
    log = redo.stdout + redo.stderr
    assert redo.returncode == 0, log
    assert "subtle/oracle/seed=42: AUROC 1.000" in log and "ArrowInvalid" not in log
    assert isinstance(JobResult.load(tampered).success_rate, float)
    assert sorted(pd.read_parquet(table)["metric"]) == ["none", "oracle"]


# ------------------------------------------------------------ rejected before anything is made


@pytest.mark.parametrize("bad", ["policy.lr=-1", "threads=0", "+foo=1", "rerun.mode=bogus"])
def test_a_rejected_config_creates_nothing_under_a_fresh_outputs_folder(
    tmp_path: Path, bad: str, capsys: pytest.CaptureFixture[str]
) -> None:
    fresh = tmp_path / "fresh"
    done = run_main(main, bad, *SMOKE, f"paths.outputs={fresh}", capture=capsys)
    assert done.returncode != 0 and "config rejected" in done.stderr
    assert "Traceback" not in done.stderr
    assert not fresh.exists(), sorted(str(p) for p in fresh.rglob("*"))


@pytest.mark.parametrize("mode", [(), ("-m",)], ids=["run", "multirun"])
def test_a_rejected_config_fails_in_a_fresh_process_with_a_message_and_makes_no_job(
    tmp_path: Path, mode: tuple[str, ...]
) -> None:
    """What a user sees: the exit status, one line naming the value, no traceback, no job made."""
    done = cli("study.run", *mode, "policy.lr=-1", *SMOKE, f"paths.outputs={tmp_path}")
    log = done.stdout + done.stderr  # a sweep logs to stdout and records the traceback in the job folder
    assert done.returncode == 1 and "policy.lr=-1.0 is out of range" in log
    assert "Traceback" not in log
    assert not list(tmp_path.rglob("result.json")) and not list(tmp_path.rglob("scores.csv"))


# ------------------------------------------------------------ pools too small for the metric


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            ["metric=bc_loss", "scale.pool_size=4", "scale.n_train=1"],
            "scale.pool_size=4 is too small for metric 'bc_loss' with metric.folds=5: it needs at least "
            "5 demos; raise scale.pool_size or lower metric.folds",
        ),
        (
            ["metric=policy_disagreement", "scale.pool_size=1", "scale.n_train=1"],
            "scale.pool_size=1 is too small for metric 'policy_disagreement'",
        ),
        (
            ["metric=knn", "scale.pool_size=1", "scale.n_train=1"],
            "scale.pool_size=1 is too small for metric 'knn'",
        ),
    ],
)
def test_a_pool_too_small_for_the_metric_is_refused_before_any_work(
    tmp_path: Path, overrides: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """In this process, as the rejections above (the fresh-process path is tested there)."""
    done = run_main(main, *overrides, *SMOKE, f"paths.outputs={tmp_path / 'out'}", capture=capsys)
    assert done.returncode != 0
    assert f"config rejected: {message}" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists(), "no pool built, no job folder"


# ------------------------------------------------------------ a degenerate Demo-SCORE


@pytest.mark.parametrize("degenerate", ["metric.n_rollouts=1", "metric.n_neighbours=100000"])
def test_a_demo_score_whose_rollouts_all_fail_is_a_failed_job(
    tmp_path: Path, degenerate: str, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ("metric=demo_score", degenerate, *SMOKE, f"paths.outputs={tmp_path}")
    done = run_main(main, *args, capture=capsys)  # a job that fails in its work, in this process
    assert done.returncode != 0
    (folder,) = {p.parent for p in tmp_path.rglob(layout.CONFIG)}
    assert not (folder / layout.RESULT).exists(), "no result that curates by demo id"
    failure = json.loads((folder / layout.FAILURE).read_text())
    assert failure["status"] == "failed"
    assert "rollouts of the pool's policy failed" in failure["error"]
    assert "metric.n_rollouts" in failure["error"] and "metric.n_rollouts" in done.stderr


# ------------------------------------------------------------ two sweeps into one outputs folder


def test_a_job_folder_is_locked_by_one_process_at_a_time(tmp_path: Path) -> None:
    probe = f"from study.pipeline import lock; print(lock.try_lock({str(tmp_path)!r}))"

    def other_process_gets_it() -> bool:
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
        return out.stdout.strip() == "True"

    assert lock.try_lock(tmp_path) and lock.try_lock(tmp_path)  # re-entrant within a process
    assert not other_process_gets_it()
    lock.unlock(tmp_path)
    assert other_process_gets_it()  # and that process's exit released it again
    assert lock.try_lock(tmp_path)
    lock.unlock(tmp_path)


def test_a_file_system_that_refuses_flock_runs_jobs_unlocked_with_one_warning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """Some NFS mounts answer flock with ENOLCK: the job then runs (its result check and code hash
    still guard the resume), and the refusal is said once per folder of jobs."""
    import errno
    import fcntl

    def refuse(fd: int, operation: int) -> None:
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", refuse)
    jobs = [tmp_path / f"seed={seed}" for seed in range(2)]
    for job in jobs:
        job.mkdir()
    with caplog.at_level("WARNING"):
        assert all(lock.try_lock(job) for job in jobs)
    assert caplog.text.count("refuses flock") == 1 and str(tmp_path) in caplog.text
    for job in jobs:
        lock.unlock(job)
    monkeypatch.setattr(fcntl, "flock", lambda fd, op: (_ for _ in ()).throw(OSError(errno.EIO, "I/O error")))
    with pytest.raises(OSError, match="I/O error"):  # any other failure is not taken for "no flock"
        lock.try_lock(jobs[0])


def test_two_identical_sweeps_compute_each_job_once(tmp_path: Path) -> None:
    sweep = [sys.executable, "-m", "study.run", "-m", "metric=none,oracle", *SMOKE, "policy.steps=300"]
    sweep.append(f"paths.outputs={tmp_path}")
    first_job = layout.job_dir(tmp_path, "smoke", "subtle", "none", 42, "policy.steps=300")
    first_out = tmp_path / "first.log"
    with first_out.open("w") as out:
        first = subprocess.Popen(sweep, cwd=PROJECT_ROOT, env=ENV, stdout=out, stderr=subprocess.STDOUT)
    deadline = time.time() + 120
    while not (first_job / layout.CONFIG).exists() and time.time() < deadline:
        time.sleep(0.05)
    first.send_signal(signal.SIGSTOP)  # the first sweep holds its first job, mid-way, while the second runs
    try:
        second = subprocess.run(sweep, cwd=PROJECT_ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    finally:
        first.send_signal(signal.SIGCONT)
    first.wait(timeout=300)
    first_log = first_out.read_text()
    second_log = second.stdout + second.stderr
    assert first.returncode == 0 and second.returncode == 0, first_log + second_log
    assert "subtle/none/seed=42: running in another process, skipped" in second_log
    computed = [line for line in (first_log + second_log).splitlines() if "seed=42: AUROC" in line]
    assert len(computed) == 2, "each of the two jobs computed once, by one of the sweeps"
    assert "subtle/oracle/seed=42: already finished with this config, skipped" in first_log
    assert sorted(pd.read_parquet(layout.results_path(tmp_path))["metric"]) == ["none", "oracle"]
