"""Inputs that used to run without a word and give a wrong answer: each is refused, naming the key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from study.checks import ConfigError, require_int
from study.metrics.knn import KNN
from study.pipeline.config import PROJECT_ROOT, project_path
from study.pipeline.run import main
from study.report import scorecard
from tests.conftest import run_main

SMOKE = ("scale=smoke", "rerun=off")  # a pool of 40 demos


@pytest.mark.parametrize("n_boot", ["0", "1", "99", "-5"])
def test_the_scorecard_refuses_too_few_bootstrap_resamples(
    n_boot: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """0 printed [nan, nan]; 1 a CI that could exclude its own point estimate."""
    with pytest.raises(SystemExit) as done:
        scorecard.main(["--metric", "knn", "--outputs", str(tmp_path), "--n-boot", n_boot])
    assert done.value.code == 2
    assert f"--n-boot {n_boot} is out of range: allowed integers >= 100" in capsys.readouterr().err


def test_the_scorecard_takes_a_hundred_resamples(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert scorecard.main(["--metric", "knn", "--outputs", str(tmp_path), "--n-boot", "100"]) == 2
    assert "has no finished job" in capsys.readouterr().err  # past the check: nothing to score here


def test_a_knn_k_beyond_the_pool_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """It ran as k = pool - 1 without a word."""
    done = run_main(main, "metric=knn", "metric.k=40", *SMOKE, f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode != 0 and "Traceback" not in done.stderr
    assert (
        "config rejected: scale.pool_size=40 is too small for metric 'knn' with metric.k=40 (each demo's k "
        "nearest other demos): it needs at least 41 demos; raise scale.pool_size or lower metric.k"
    ) in done.stderr
    assert not tmp_path.exists() or not any(tmp_path.iterdir())


def test_knn_needs_k_other_demos_in_its_pool_unless_its_neighbours_are_clean_demos() -> None:
    KNN(k=5).check_pool_size(6)
    with pytest.raises(ConfigError, match="metric.k=5"):
        KNN(k=5).check_pool_size(5)
    KNN(k=5, fit_on="clean_set").check_pool_size(2)  # its neighbours come from the clean set


@pytest.mark.parametrize("value", ["true", "false"])
def test_a_bool_is_refused_where_an_int_is_expected(
    value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`metric.k=true` ran as k=1."""
    done = run_main(
        main, "metric=knn", f"metric.k={value}", *SMOKE, f"paths.outputs={tmp_path}", capture=capsys
    )
    assert done.returncode != 0
    assert "config rejected" in done.stderr
    assert f"metric.k={value.title()} is out of range: allowed integers >= 1" in done.stderr


def test_require_int_takes_integral_numbers_and_no_bool() -> None:
    assert require_int("k", np.int64(3), 1) == 3 and require_int("k", 2.0, 1) == 2
    for bad in (True, False, np.bool_(True), 2.5, "3"):
        with pytest.raises(ConfigError, match="k="):
            require_int("k", bad, 0)


@pytest.mark.parametrize("mode", [(), ("-m",)], ids=["run", "multirun"])
def test_an_empty_outputs_folder_is_refused_and_nothing_lands_in_the_project(
    mode: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    """`paths.outputs=''` was the project root: runs/ and cache/ written into the repository."""
    before = {p.name for p in PROJECT_ROOT.iterdir()}
    done = run_main(main, *mode, "paths.outputs=''", *SMOKE, capture=capsys)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert "config rejected: paths.outputs (or --outputs) = '' is empty" in done.stderr
    assert {p.name for p in PROJECT_ROOT.iterdir()} == before
    with pytest.raises(ConfigError, match="is empty"):
        project_path("  ")


def test_an_empty_outputs_option_is_refused_by_a_command_in_one_line() -> None:
    """`--outputs ''` was the project root too; now the command's one line names the option."""
    from study.pipeline import aggregate

    with pytest.raises(SystemExit) as done:
        aggregate.main(["--outputs", ""])
    assert str(done.value.code).startswith(
        "study.aggregate: error: paths.outputs (or --outputs) = '' is empty"
    )
