"""A full disk or a read-only folder: one line (path, free space, the fix) and a non-zero exit from
every command, no traceback, no partial file moved into place, a failure record where one can be
written. Simulated by a write that raises OSError(ENOSPC | EROFS), never by mounting anything."""

from __future__ import annotations

import errno
import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from study import atomic
from study.pipeline import aggregate, layout
from study.pipeline import job as pipeline_job
from study.pipeline import result as pipeline_result
from study.pipeline import run as pipeline_run
from study.report import headline, scorecard
from tests.conftest import run_captured, run_main

FULL = OSError(errno.ENOSPC, "No space left on device")
READ_ONLY = OSError(errno.EROFS, "Read-only file system")
DETECT = ("stage=detect", "scale=smoke", "rerun=off")


def _refuse(error: OSError):  # noqa: ANN202  # a stand-in for any writer
    def write(*args: object, **kwargs: object) -> None:
        raise OSError(error.errno, error.strerror)  # a fresh one, naming no file, as deep writers do

    return write


def _refused_write_text(error: OSError):  # noqa: ANN202  # study.atomic.write_text on a refusing disk
    def write_text(path: Path, text: str) -> None:
        with atomic.atomic_path(path) as tmp:
            tmp.write_bytes(text.encode()[: len(text) // 2])  # what fitted before the disk refused
            raise OSError(error.errno, error.strerror)

    return write_text


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sweep")
    done = run_captured(pipeline_run.main, "-m", "metric=none,oracle", *DETECT, f"paths.outputs={out}")
    assert done.returncode == 0, done.stderr[-2000:]
    return out


@pytest.fixture
def outputs(sweep: Path, tmp_path: Path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(sweep, out, ignore=shutil.ignore_patterns(".lock"))
    return out


def _parts(folder: Path) -> list[Path]:
    return sorted(folder.rglob("*.part"))


@pytest.mark.parametrize(
    ("error", "fix"), [(FULL, "free some space there"), (READ_ONLY, "make that folder writable")]
)
def test_a_refused_write_keeps_the_old_file_and_names_itself_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, error: OSError, fix: str
) -> None:
    target = tmp_path / "result.json"
    atomic.write_text(target, "old")
    monkeypatch.setattr(Path, "write_text", _refuse(error))
    with pytest.raises(OSError) as raised:
        atomic.write_text(target, "new")
    monkeypatch.undo()
    assert raised.value.filename == str(target) and target.read_text() == "old" and not _parts(tmp_path)
    line = atomic.write_problem(raised.value)
    assert line is not None and "\n" not in line
    assert line.startswith(f"cannot write {target}: {error.strerror} (") and "free there); " + fix in line
    assert atomic.write_problem(ValueError("not a disk")) is None


def test_the_aggregate_command_on_a_full_disk(outputs: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    table = layout.results_path(outputs)
    before = table.read_bytes()
    monkeypatch.setattr(pd.DataFrame, "to_parquet", _refuse(FULL))
    with pytest.raises(SystemExit) as done:
        aggregate.main(["--outputs", str(outputs)])
    message = str(done.value.code)
    assert message.startswith(f"study.aggregate: error: cannot write {table}: No space left on device (")
    assert "free some space there" in message
    assert table.read_bytes() == before and not _parts(outputs)


def test_a_job_on_a_full_disk_fails_in_one_line_and_records_its_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(pipeline_job, "write_text", _refused_write_text(FULL))  # scores.csv
    done = run_main(pipeline_run.main, "metric=oracle", *DETECT, f"paths.outputs={tmp_path}", capture=capsys)
    folder = layout.job_dir(tmp_path, "smoke", "subtle", "oracle", 42, "stage=detect")
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert (
        f"subtle/oracle/seed=42: FAILED: cannot write {folder / layout.SCORES}: No space left" in done.stderr
    )
    assert not (folder / layout.SCORES).exists() and not (folder / layout.RESULT).exists()
    assert not _parts(tmp_path)
    assert "No space left on device" in json.loads((folder / layout.FAILURE).read_text())["error"]


def test_a_job_whose_result_cannot_be_written_names_the_read_only_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(pipeline_result, "write_text", _refused_write_text(READ_ONLY))  # result.json
    done = run_main(pipeline_run.main, "metric=oracle", *DETECT, f"paths.outputs={tmp_path}", capture=capsys)
    folder = layout.job_dir(tmp_path, "smoke", "subtle", "oracle", 42, "stage=detect")
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert f"cannot write {folder / layout.RESULT}: Read-only file system" in done.stderr
    assert "make that folder writable" in done.stderr and not (folder / layout.RESULT).exists()


def test_a_job_whose_folder_refuses_even_its_lock_fails_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import os

    real_open = os.open

    def read_only(path: object, *args: object, **kwargs: object) -> int:
        if str(path).endswith(layout.LOCK):
            raise OSError(errno.EROFS, "Read-only file system", str(path))
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(os, "open", read_only)
    done = run_main(pipeline_run.main, "metric=oracle", *DETECT, f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert "FAILED: cannot write" in done.stderr and ".lock: Read-only file system" in done.stderr


def test_the_report_commands_on_a_read_only_folder(
    outputs: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    readme = outputs / "README.md"

    def rewrite(outputs: Path, readme: Path) -> None:
        _refused_write_text(READ_ONLY)(readme, "new")

    monkeypatch.setattr(headline, "update_length", rewrite)
    with pytest.raises(SystemExit) as done:
        headline.main(["--outputs", str(outputs), "--readme", str(readme), "--length"])
    assert str(done.value.code).startswith(f"study.report.headline: error: cannot write {readme}: Read-only")
    card = layout.scorecard_dir(outputs, "oracle") / "scorecard.md"
    monkeypatch.setattr(scorecard, "build", lambda *a, **k: _refused_write_text(FULL)(card, "x"))
    with pytest.raises(SystemExit) as done:
        scorecard.main(["--metric", "oracle", "--outputs", str(outputs)])
    assert str(done.value.code).startswith(f"study.report.scorecard: error: cannot write {card}: No space")
    assert not card.exists() and not _parts(outputs)
