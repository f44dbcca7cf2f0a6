"""Job folders derived from every result-changing choice, and the data-loss defects they fixed."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from study.pipeline import layout
from study.pipeline.config import PROJECT_ROOT
from study.pipeline.result import JobResult
from study.pipeline.run import build_spec, main
from tests.conftest import cli, compose_config, run_main


def job_folder(*overrides: str) -> str:
    """The folder Hydra would run a job in, relative to paths.outputs."""
    cfg = compose_config(*overrides, hydra=True)
    return str(Path(cfg.hydra.run.dir).relative_to(Path(cfg.paths.outputs)))


def test_a_default_job_folder_is_readable() -> None:
    assert job_folder("paths.outputs=/o") == "runs/paper/subtle/knn/seed=42"
    assert (
        job_folder("paths.outputs=/o", "scale=smoke", "regime=structural")
        == "runs/smoke/structural/knn/seed=42"
    )


@pytest.mark.parametrize(
    ("override", "variant"),
    [
        ("policy.lr=0.001", "policy.lr=0.001"),
        ("sim.obs_noise=0.02", "sim.obs_noise=0.02"),
        ("defects.release_x=0.0", "defects.release_x=0"),
        ("regime.contamination=0.2", "regime.contamination=0.2"),
        ("curation.keep_fraction=0.5", "curation.keep_fraction=0.5"),
        ("metric.k=3", "metric.k=3"),
        ("scale.pool_size=500", "scale.pool_size=500"),
        ("evaluation.seed_offset=7", "evaluation.seed_offset=7"),
    ],
)
def test_every_result_changing_value_names_its_own_folder(override: str, variant: str) -> None:
    assert job_folder("paths.outputs=/o", override) == f"runs/paper/subtle/knn/{variant}/seed=42"


def test_values_that_do_not_change_results_share_the_folder() -> None:
    base = job_folder("paths.outputs=/o")
    assert job_folder("paths.outputs=/o", "rerun=off", "threads=2", "+experiment=paper") == base
    assert job_folder("paths.outputs=/o", "policy.lr=3e-4") == base  # the default, typed out
    assert job_folder("paths.outputs=/o", "evaluation.seed_offset=1000003") == base  # = EvalConfig's


def test_a_metric_from_a_users_search_path_has_its_own_baseline() -> None:
    """The baseline a variant is measured against is composed by Hydra with the job's search path,
    so a user's metric (examples/own_metric) is its own default, and its options name the folder."""
    searchpath = f"hydra.searchpath=[file://{PROJECT_ROOT / 'examples/own_metric/own_metric/conf'}]"
    assert job_folder("paths.outputs=/o", "metric=jerk", searchpath) == "runs/paper/subtle/jerk/seed=42"
    assert (
        job_folder("paths.outputs=/o", "metric=jerk", "metric.ee_columns=[0,1]", searchpath)
        == "runs/paper/subtle/jerk/metric.ee_columns=[0,1]/seed=42"
    )


def test_smoke_and_paper_scale_never_share_a_folder() -> None:
    assert job_folder("paths.outputs=/o", "scale=smoke") != job_folder("paths.outputs=/o")


@pytest.mark.parametrize(("scale", "demos", "rollouts"), [("paper", 400, 50), ("smoke", 40, 6)])
def test_each_scale_sets_its_recording_caps(
    compose, scale: str, demos: int, rollouts: int, tmp_path: Path
) -> None:
    spec = build_spec(compose(f"scale={scale}"), tmp_path)
    assert (spec.rerun.max_demos, spec.rerun.max_rollouts) == (demos, rollouts)


def test_the_results_table_carries_the_distinguishing_columns(tmp_path: Path) -> None:
    args = ["metric=none", "scale=smoke", "rerun=off", f"paths.outputs={tmp_path}"]
    assert cli("study.run", "-m", *args, "policy.lr=1e-4,3e-4").returncode == 0
    table = pd.read_parquet(layout.results_path(tmp_path)).set_index("variant")
    assert sorted(table.index) == ["", "policy.lr=0.0001"]
    assert table.loc["policy.lr=0.0001", "policy.lr"] == "0.0001"
    assert table["path"].nunique() == 2


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    outputs = tmp_path_factory.mktemp("done")
    done = cli("study.run", "metric=none", "scale=smoke", "rerun=off", f"paths.outputs={outputs}")
    assert done.returncode == 0, done.stderr
    return outputs


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.name != "run.log"}


@pytest.mark.parametrize("mode", ["run", "multirun"])
@pytest.mark.parametrize("bad", ["rerun.mode=bogus", "threads=0", "policy.lr=-1"])
def test_a_rejected_config_never_touches_a_finished_result(
    finished: Path, mode: str, bad: str, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = layout.job_dir(finished, "smoke", "subtle", "none", 42)
    before = _snapshot(folder)
    args = ["metric=none", "scale=smoke", "rerun=off", f"paths.outputs={finished}", bad]
    done = run_main(main, *(["-m"] if mode == "multirun" else []), *args, capture=capsys)
    assert done.returncode != 0
    after = _snapshot(folder)
    assert after.pop(layout.FAILURE, None) is None or mode == "multirun"
    after.pop(layout.TRACEBACK, None)
    assert after == before, "result.json, scores, policy and config.yaml are all kept"
    if mode == "multirun" and layout.results_path(finished).exists():  # a sweep refused before any job
        table = pd.read_parquet(layout.results_path(finished))  # aggregates nothing (test_silent_cases_45)
        assert list(table["metric"]) == ["none"], "the finished job stays in results.parquet"
    (folder / layout.FAILURE).unlink(missing_ok=True)
    (folder / layout.TRACEBACK).unlink(missing_ok=True)


def test_a_corrupt_result_is_an_unfinished_job_and_the_rest_aggregate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["-m", "metric=none,oracle", "scale=smoke", "rerun=off", f"paths.outputs={tmp_path}"]
    assert run_main(main, *args, capture=capsys).returncode == 0  # the finished sweep; then as a user would
    corrupt = layout.job_dir(tmp_path, "smoke", "subtle", "oracle", 42) / layout.RESULT
    corrupt.write_text('{"regime": "subtle", "metric": ')
    done = cli("study.run", "-m", "metric=none", "scale=smoke", "rerun=off", f"paths.outputs={tmp_path}")
    assert done.returncode == 0, done.stderr
    log = done.stdout + done.stderr
    assert "corrupt" in log and str(corrupt) in log
    assert list(pd.read_parquet(layout.results_path(tmp_path))["metric"]) == ["none"]
    redo = cli("study.run", *args)  # resume treats it as unfinished and computes it again
    assert redo.returncode == 0, redo.stderr
    assert JobResult.load(corrupt).metric == "oracle"


def test_a_config_error_in_a_sweep_is_recorded_and_the_sweep_exits_non_zero(tmp_path: Path) -> None:
    """(A value out of range refuses the whole sweep before any job: test_silent_cases_45; an error that
    only building the job finds is recorded in its folder.)"""
    done = cli(
        "study.run",
        "-m",
        "metric=none",
        "seed=1,2",
        "+rerun.max_demoz=1",
        "scale=smoke",
        f"paths.outputs={tmp_path}",
    )
    assert done.returncode != 0
    failures = sorted(tmp_path.rglob(layout.FAILURE))
    assert len(failures) == 2
    assert "rerun.max_demoz (did you mean rerun.max_demos?)" in json.loads(failures[0].read_text())["error"]


def test_no_curation_rejects_a_keep_fraction_it_would_ignore(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ("metric=none", "curation.keep_fraction=5", "scale=smoke", f"paths.outputs={tmp_path}")
    done = run_main(main, *args, capture=capsys)  # rejected before any work: no fresh process needed
    assert done.returncode != 0 and "curation.keep_fraction=5.0 is out of range" in done.stderr
