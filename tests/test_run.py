"""The Hydra runner: composition, the real CLI, resume, kill, failures, the results table."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from omegaconf import OmegaConf

from study.metrics import CONDITIONS, NO_CURATION, ORACLE
from study.pipeline import layout
from study.pipeline.config import PROJECT_ROOT
from study.pipeline.run import build_spec, main

from .conftest import ENV, cli, run_main


def job_dir(outputs: Path, regime: str, metric: str, seed: int = 42, variant: str = "") -> Path:
    return layout.job_dir(outputs, "smoke", regime, metric, seed, variant)


@pytest.mark.parametrize("metric", CONDITIONS)
@pytest.mark.parametrize("regime", ["subtle", "structural"])
def test_every_metric_and_regime_composes_into_a_typed_job(compose, tmp_path: Path, regime: str, metric: str):
    cfg = compose(f"regime={regime}", f"metric={metric}", "scale=smoke")
    spec = build_spec(cfg, tmp_path)
    assert spec.regime.name == regime and spec.metric_name == metric
    assert (spec.metric is None) == (metric in (ORACLE, NO_CURATION))
    assert spec.scale.name == "smoke" and spec.policy.steps == 60


@pytest.mark.parametrize(
    "group",
    [
        "rerun=off",
        "rerun=save",
        "rerun=spawn",
        "scale=paper",
        "+experiment=paper",
        "+experiment=policy_aware",
    ],
)
def test_other_groups_compose(compose, tmp_path: Path, group: str) -> None:
    spec = build_spec(compose(group), tmp_path)
    assert spec.seed == 42
    if group == "scale=paper":
        assert (spec.scale.pool_size, spec.scale.n_train, spec.scale.n_rollouts) == (400, 150, 50)


def test_config_hash_ignores_paths_but_not_numbers(compose, tmp_path: Path) -> None:
    a = build_spec(compose("paths.outputs=/a", "rerun=off"), tmp_path).config_hash
    b = build_spec(compose("paths.outputs=/b"), tmp_path).config_hash
    c = build_spec(compose("sim.obs_noise=0.02"), tmp_path).config_hash
    assert a == b != c


def test_typos_and_wrong_types_fail_at_compose_time(compose) -> None:
    with pytest.raises(Exception, match="horizn"):
        compose("sim.horizn=5")
    with pytest.raises(Exception, match="seed"):
        compose("seed=abc")


def test_out_of_range_values_fail_before_any_work(compose, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="regime.contamination"):
        build_spec(compose("regime.contamination=1.5"), tmp_path)
    with pytest.raises(ValueError, match="sim.horizon"):
        build_spec(compose("sim.horizon=0"), tmp_path)


TWO_JOBS = ("study.run", "-m", "metric=knn,iforest", "regime=structural", "scale=smoke")  # the README's


@pytest.fixture(scope="module")
def two_job_sweep(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess[str]]:
    outputs = tmp_path_factory.mktemp("sweep")
    return outputs, cli(*TWO_JOBS, f"paths.outputs={outputs}")


def test_the_users_two_job_multirun(two_job_sweep) -> None:
    outputs, done = two_job_sweep
    assert done.returncode == 0, done.stderr
    for metric in ("knn", "iforest"):
        folder = job_dir(outputs, "structural", metric)
        result = json.loads((folder / "result.json").read_text())
        assert result["metric"] == metric and result["status"] == "ok"
        assert {"scores.csv", "policy.pt", "recording.rrd", "config.yaml"} <= {
            p.name for p in folder.iterdir()
        }
        scores = pd.read_csv(folder / "scores.csv")
        assert list(scores.columns[:5]) == ["demo_id", "score", "rank", "kept", "defect"]
        assert f"structural/{metric}/seed=42: AUROC" in done.stdout + done.stderr
    table = pd.read_parquet(outputs / "results.parquet")
    assert sorted(table["metric"]) == ["iforest", "knn"]
    assert {"regime", "metric", "seed", "scale", "auroc", "success_rate"} <= set(table.columns)


def test_rerun_skips_finished_jobs(two_job_sweep) -> None:
    outputs, _ = two_job_sweep
    result = job_dir(outputs, "structural", "knn") / "result.json"
    before = result.stat().st_mtime_ns
    again = cli(*TWO_JOBS, f"paths.outputs={outputs}")
    assert again.returncode == 0, again.stderr
    assert (again.stdout + again.stderr).count("already finished with this config, skipped") == 2
    assert result.stat().st_mtime_ns == before


def test_a_changed_config_is_not_skipped(two_job_sweep) -> None:
    outputs, _ = two_job_sweep
    done = cli(
        "study.run",
        "metric=knn",
        "regime=structural",
        "scale=smoke",
        "rerun=off",
        "policy.lr=1e-4",
        f"paths.outputs={outputs}",
    )
    assert done.returncode == 0, done.stderr
    assert "skipped" not in done.stdout + done.stderr


def test_a_killed_job_leaves_no_result_and_is_redone(tmp_path: Path) -> None:
    args = [
        "metric=length",
        "regime=subtle",
        "scale=smoke",
        "policy.steps=4000",
        "rerun=off",
        f"paths.outputs={tmp_path}",
    ]
    proc = subprocess.Popen(
        [sys.executable, "-m", "study.run", *args],
        cwd=PROJECT_ROOT,
        env=ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    folder = job_dir(tmp_path, "subtle", "length", variant="policy.steps=4000")
    deadline = time.time() + 300  # a loaded machine may take a minute to start it
    while not any((tmp_path / "cache").glob("datasets/*.npz")) and time.time() < deadline:
        time.sleep(0.1)
    assert any((tmp_path / "cache").glob("datasets/*.npz")), "the job never built its pool"
    time.sleep(0.5)  # now inside training
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (folder / "result.json").exists()
    assert not list(folder.glob(".*.part")) and not (folder / "scores.csv").exists()
    assert (folder / layout.LOCK).exists()  # the killed process held it: its lock died with it
    redo = cli("study.run", *args)
    assert redo.returncode == 0, redo.stderr
    assert json.loads((folder / "result.json").read_text())["status"] == "ok"


# n_train=30 fits the 40-demo pool under `none` but not the 24 demos `oracle` keeps: one job fails.
ONE_FAILING_JOB = ("-m", "metric=oracle,none", "scale=smoke", "scale.n_train=30", "rerun=off")


def test_a_failing_job_is_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    done = cli("study.run", *ONE_FAILING_JOB, f"paths.outputs={tmp_path}")
    assert done.returncode != 0
    failed = job_dir(tmp_path, "subtle", "oracle", variant="scale.n_train=30")
    assert not (failed / "result.json").exists()
    failure = json.loads((failed / "failure.json").read_text())
    assert failure["status"] == "rejected" and "scale.n_train=30" in failure["error"]
    assert "Traceback" in (failed / "traceback.txt").read_text()
    assert (job_dir(tmp_path, "subtle", "none", variant="scale.n_train=30") / "result.json").exists()
    table = pd.read_csv(tmp_path / "results.csv")
    assert list(table["metric"]) == ["none"]


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("metric=wobble", "Could not find 'metric/wobble'"),
        ("regime=chaos", "Available options"),
        ("seed=abc", "seed"),
        ("regime.contamination=1.5", "regime.contamination=1.5 is out of range"),
        ("curation.keep_fraction=0", "curation.keep_fraction=0"),
        ("scale.n_train=500", "scale.n_train=500 is larger than the kept pool"),
        ("scale.n_train=0", "scale.n_train=0 is out of range"),
        ("scale.n_train=-1", "scale.n_train=-1 is out of range"),
        ("scale.n_rollouts=0", "scale.n_rollouts=0 is out of range"),
        ("scale.pool_size=0", "scale.pool_size=0 is out of range"),
        ("policy.std_floor=0", "policy.std_floor=0.0 is out of range"),
        ("policy.weight_decay=-1", "policy.weight_decay=-1.0 is out of range"),
        ("policy.warmup_steps=-5", "policy.warmup_steps=-5 is out of range"),
        ("threads=0", "threads=0 is out of range"),
        ("seed=-1", "seed=-1 is out of range"),
        ("seed=1e20", "seed"),
        ("rerun.mode=bogus", "rerun.mode='bogus' is out of range"),
        ("rerun.max_demos=-1", "rerun.max_demos=-1 is out of range"),
        ("+policy.lrr=1", "policy.lrr (did you mean policy.lr?)"),
        ("+foo=1", "unknown config key(s): foo"),
    ],
)
def test_bad_overrides_fail_clearly_and_leave_no_job_folder(
    tmp_path: Path, override: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """The CLI's own `main`, in this process (a fresh one costs seconds of imports a case;
    `test_bad_inputs` runs rejected configs in fresh processes)."""
    done = run_main(main, override, "scale=smoke", "rerun=off", f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode != 0
    assert message in done.stderr
    assert "Traceback" not in done.stderr  # a config error is a message, not a crash
    assert not (tmp_path / "runs").exists(), "nothing made, not even an empty runs/"


def test_help_and_cfg_job_work(capsys: pytest.CaptureFixture[str]) -> None:
    helped = run_main(main, "--help", capture=capsys)
    assert helped.returncode == 0
    regimes = next(line for line in helped.stdout.splitlines() if line.startswith("regime: "))
    assert {"structural", "subtle", "early_release"} <= set(regimes.removeprefix("regime: ").split(", "))
    shown = run_main(main, "--cfg", "job", "metric=knn", "regime=structural", capture=capsys)
    assert shown.returncode == 0
    cfg = OmegaConf.create(shown.stdout)
    assert cfg.metric.name == "knn" and cfg.regime.injectors == ["early_release"]


def test_aggregate_on_demand_lists_results(two_job_sweep) -> None:
    outputs, _ = two_job_sweep
    done = cli("study.aggregate", "--outputs", str(outputs))
    assert done.returncode == 0, done.stderr
    assert len(pd.read_csv(outputs / "results.csv")) == len(list(outputs.glob("runs/**/result.json")))


def test_submitit_local_launcher_runs_the_jobs(tmp_path: Path) -> None:
    done = cli(
        "study.run",
        "-m",
        "metric=oracle,none",
        "hydra/launcher=local",
        "scale=smoke",
        "rerun=off",
        f"paths.outputs={tmp_path}",
    )
    assert done.returncode == 0, done.stderr
    assert sorted(pd.read_csv(tmp_path / "results.csv")["metric"]) == ["none", "oracle"]


def test_a_single_job_whose_loss_turns_nan_is_recorded_as_failed(tmp_path: Path) -> None:
    done = cli(
        "study.run",
        "metric=none",
        "scale=smoke",
        "policy.lr=1e12",
        "policy.warmup_steps=1",
        "rerun=off",
        f"paths.outputs={tmp_path}",
    )
    assert done.returncode != 0 and "policy.lr" in done.stderr
    folder = job_dir(tmp_path, "subtle", "none", variant="policy.lr=1e+12,policy.warmup_steps=1")
    assert "policy.lr" in json.loads((folder / "failure.json").read_text())["error"]
    assert not (folder / "result.json").exists()
