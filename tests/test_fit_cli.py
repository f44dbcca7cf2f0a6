"""`python -m study.fit`'s refusals: each before the search (minutes of work), naming the flag and the fix."""

from __future__ import annotations

import errno
import tempfile
from pathlib import Path

import pytest

from study.fit import __main__ as fit_cli
from study.pipeline.config import CONF

SMOKE = ["--scale", "smoke", "--fit-seeds", "1000", "--heldout-seeds", "0"]


@pytest.fixture
def no_search(monkeypatch: pytest.MonkeyPatch) -> None:
    """The search must never start for a refused command: it fails the test if it does."""

    def searched(*args: object, **kwargs: object) -> None:
        raise AssertionError("the search ran before the refusal")

    monkeypatch.setattr(fit_cli, "auroc_tables", searched)


def _refusal(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as done:
        fit_cli.main(argv)
    assert done.value.code == 2
    return capsys.readouterr().err


@pytest.mark.parametrize("name", ["ours", "author_code", "followup"])
def test_a_fit_never_overwrites_a_built_in_reading(
    name: str, tmp_path: Path, no_search: None, capsys: pytest.CaptureFixture[str]
) -> None:
    before = (CONF / "reading" / f"{name}.yaml").read_bytes()
    err = _refusal([*SMOKE, "--name", name, "--outputs", str(tmp_path)], capsys)
    assert f"--name {name}" in err and "built-in reading" in err and "Choose another name" in err
    assert (CONF / "reading" / f"{name}.yaml").read_bytes() == before
    # nor elsewhere: a reading of that name in another --conf-dir is shadowed by the shipped one
    err = _refusal([*SMOKE, "--name", name, "--outputs", str(tmp_path), "--conf-dir", str(tmp_path)], capsys)
    assert "built-in reading" in err and not (tmp_path / "reading" / f"{name}.yaml").exists()


@pytest.mark.parametrize("name", ["a/b", "", "../x", "a.b", "/tmp/x"])
def test_a_reading_name_is_a_plain_file_stem(
    name: str, tmp_path: Path, no_search: None, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _refusal([*SMOKE, "--name", name, "--outputs", str(tmp_path), "--conf-dir", str(tmp_path)], capsys)
    assert f"--name {name!r} is not a reading name" in err and "no path separators" in err
    assert not (tmp_path / "reading").exists() or not any((tmp_path / "reading").iterdir())


def test_the_fits_own_reading_may_be_rewritten(tmp_path: Path) -> None:
    """`paper_fit` (fitted: true) is the fit's output, the default `make fit` rewrites."""
    args = fit_cli.parse([*SMOKE, "--outputs", str(tmp_path)])
    assert args.name == "paper_fit" and not fit_cli.built_in("paper_fit")


def test_a_conf_dir_that_is_not_a_folder_is_refused_before_the_search(
    tmp_path: Path, no_search: None, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    err = _refusal([*SMOKE, "--name", "mine", "--outputs", str(tmp_path), "--conf-dir", str(blocker)], capsys)
    assert f"--conf-dir: cannot write into {blocker / 'reading'}" in err and "Traceback" not in err


@pytest.mark.parametrize("code", [errno.EROFS, errno.ENOSPC, errno.EACCES])
def test_a_read_only_or_full_conf_dir_is_refused_before_the_search(
    code: int,
    tmp_path: Path,
    no_search: None,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    conf = tmp_path / "conf"
    real = tempfile.NamedTemporaryFile

    def refused(*args: object, dir: object = None, **kwargs: object):  # noqa: A002  # tempfile's own name
        if Path(str(dir)).is_relative_to(conf):
            raise OSError(code, "simulated")
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "NamedTemporaryFile", refused)
    err = _refusal([*SMOKE, "--name", "mine", "--outputs", str(tmp_path), "--conf-dir", str(conf)], capsys)
    assert f"--conf-dir: cannot write into {conf / 'reading'} (simulated)" in err
    assert "choose another --conf-dir" in err


def test_a_fit_into_another_conf_dir_takes_a_name_no_shipped_reading_has(
    tmp_path: Path, no_search: None, capsys: pytest.CaptureFixture[str]
) -> None:
    """conf/ comes first on Hydra's search path: a paper_fit written elsewhere would be judged as the
    shipped paper_fit by the held-out check, without a word."""
    err = _refusal([*SMOKE, "--outputs", str(tmp_path), "--conf-dir", str(tmp_path / "conf")], capsys)
    assert "--name paper_fit: conf/reading/paper_fit.yaml would shadow the fit" in err
    assert fit_cli.parse([*SMOKE, "--outputs", str(tmp_path), "--conf-dir", str(tmp_path), "--name", "mine"])
