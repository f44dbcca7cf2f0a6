"""hydra/launcher=batched: its groups, and through the real CLI the folders and numbers of single jobs."""

from __future__ import annotations

import json
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
import torch
import yaml
from omegaconf import DictConfig, OmegaConf, open_dict

from hydra_plugins.study_batched_launcher.launcher import BatchedLauncher, balanced_groups

from .conftest import CONF, cli
from .test_run import ONE_FAILING_JOB, job_dir

TIMINGS = {"score_seconds", "train_seconds", "eval_seconds", "record_seconds", "total_seconds"}
EXECUTION = TIMINGS | {"train_samples_per_second", "train_group_size", "path"}
# Three trained jobs (one stack) and the same three as detect jobs (one pool's group): one sweep
# each under the batched and the default launcher, shared by the tests below.
ARGS = ("-m", "metric=knn,oracle,none", "stage=full,detect", "regime=structural", "scale=smoke")


def test_groups_are_balanced_and_never_mix_learners() -> None:
    assert [len(g) for g in balanced_groups(["a"] * 54, 9, 2)] == [9] * 6
    assert balanced_groups(["a", "a"], 9, 2) == [[0], [1]]  # two cores beat one stack of two
    assert [len(g) for g in balanced_groups(["a"] * 27, 9, 2)] == [7, 7, 7, 6]
    groups = balanced_groups(["a", "b", "a", "b", "a"], 9, 1)
    assert groups == [[0, 2, 4], [1, 3]]
    pools = ["p1", "p2", "p1", "p2"]  # jobs of one pool go side by side
    assert balanced_groups(["a"] * 4, 2, 1, order=pools) == [[0, 2], [1, 3]]


def test_a_sweep_runs_seed_by_seed_with_each_pools_jobs_side_by_side(compose) -> None:
    from hydra_plugins.study_batched_launcher.launcher import run_order

    configs = [
        compose(f"seed={seed}", f"regime={regime}", f"metric={metric}")
        for regime in ("subtle", "structural")
        for metric in ("none", "oracle")
        for seed in (10, 2)  # sweep order: seed innermost, as conf/experiment/paper.yaml
    ]
    order = [run_order(c) for c in configs]
    groups = balanced_groups(["a"] * len(configs), 4, 1, order=order)
    seeds = [[configs[i].seed for i in g] for g in groups]
    assert seeds == [[2, 2, 2, 2], [10, 10, 10, 10]]  # a whole seed before the next (numeric order)
    first = [(configs[i].regime.name, configs[i].metric.name) for i in groups[0]]
    assert first[:2] in (
        [("structural", "none"), ("structural", "oracle")],
        [("subtle", "none"), ("subtle", "oracle")],
    )


def test_the_paper_experiment_selects_the_batched_launcher(compose) -> None:
    cfg = compose("+experiment=paper", hydra=True)
    assert cfg.hydra.launcher._target_.endswith("BatchedLauncher")
    assert cfg.hydra.launcher.n_jobs == 2 and cfg.hydra.launcher.group_size == 9


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory) -> tuple[Path, Path, subprocess.CompletedProcess[str]]:
    batched, default = tmp_path_factory.mktemp("batched"), tmp_path_factory.mktemp("default")
    done = cli(
        "study.run", *ARGS, "hydra/launcher=batched", "hydra.launcher.n_jobs=1", f"paths.outputs={batched}"
    )
    assert done.returncode == 0, done.stderr
    reference = cli("study.run", *ARGS, f"paths.outputs={default}")
    assert reference.returncode == 0, reference.stderr
    return batched, default, done


def _files(outputs: Path) -> list[str]:
    return sorted(str(p.relative_to(outputs)) for p in (outputs / "runs").rglob("*") if p.is_file())


def test_batched_jobs_have_the_folders_and_numbers_of_single_jobs(sweeps) -> None:
    batched, default, done = sweeps
    assert "6 jobs in 2 group(s)" in done.stdout + done.stderr  # the stack of three, the pool's three
    assert _files(batched) == _files(default)
    ours, theirs = (pd.read_parquet(o / "results.parquet").sort_values("path") for o in (batched, default))
    full = ours["stage"] == "full"
    assert set(ours.loc[full, "train_group_size"]) == {3} and set(theirs.loc[full, "train_group_size"]) == {1}
    columns = [c for c in ours.columns if c not in EXECUTION]
    pd.testing.assert_frame_equal(
        ours[columns].reset_index(drop=True), theirs[columns].reset_index(drop=True)
    )
    for metric in ("knn", "oracle", "none"):
        a, b = job_dir(batched, "structural", metric), job_dir(default, "structural", metric)
        assert (a / "scores.csv").read_bytes() == (b / "scores.csv").read_bytes()
        wa, wb = torch.load(a / "policy.pt"), torch.load(b / "policy.pt")
        assert all(torch.equal(wa[k], wb[k]) for k in wb)
        ca, cb = (yaml.safe_load((d / "config.yaml").read_text()) for d in (a, b))
        assert {k: v for k, v in ca.items() if k != "paths"} == {k: v for k, v in cb.items() if k != "paths"}
        result = json.loads((a / "result.json").read_text())
        assert result["status"] == "ok" and result["train_seconds"] > 0


def test_a_batched_rerun_skips_finished_jobs(sweeps) -> None:
    """On two workers: each config is composed and pickled in one worker process and read in another
    (where Hydra's plugin scan has defined the launcher's schema class anew), and still finds its job."""
    batched, _, _ = sweeps
    result = job_dir(batched, "structural", "knn") / "result.json"
    before = result.stat().st_mtime_ns
    again = cli(
        "study.run", *ARGS, "hydra/launcher=batched", "hydra.launcher.n_jobs=2", f"paths.outputs={batched}"
    )
    assert again.returncode == 0, again.stderr
    assert (again.stdout + again.stderr).count("already finished with this config, skipped") == 6
    assert result.stat().st_mtime_ns == before


def test_a_failing_job_in_a_group_is_recorded_and_the_others_finish(tmp_path: Path) -> None:
    # One learner and one worker, so one group.
    done = cli(
        "study.run",
        *ONE_FAILING_JOB,
        "hydra/launcher=batched",
        "hydra.launcher.n_jobs=1",
        f"paths.outputs={tmp_path}",
    )
    assert done.returncode != 0
    assert "2 jobs in 1 group(s)" in done.stdout + done.stderr
    failed = job_dir(tmp_path, "subtle", "oracle", variant="scale.n_train=30")
    assert json.loads((failed / "failure.json").read_text())["status"] == "rejected"
    assert not (failed / "result.json").exists()
    table = pd.read_csv(tmp_path / "results.csv")
    assert list(table["metric"]) == ["none"]


def test_detect_jobs_of_one_pool_share_a_group_beside_the_stacks(sweeps) -> None:
    """stage=detect jobs have nothing to train: one pool's go in one group (its pool loaded once),
    with the folders, files and results of the default launcher (compared above)."""
    batched, _, _ = sweeps
    by_stage = pd.read_parquet(batched / "results.parquet").set_index(["stage", "metric"])
    assert set(by_stage.loc["detect", "train_group_size"]) == {0}
    assert (
        by_stage.loc["detect", "precision"].isna().all() and by_stage.loc["full", "precision"].notna().all()
    )
    detect = job_dir(batched, "structural", "knn", variant="stage=detect")
    assert (detect / "scores.csv").exists() and not (detect / "policy.pt").exists()
    assert (detect / "scores.csv").read_bytes() == (
        job_dir(batched, "structural", "knn") / "scores.csv"
    ).read_bytes()


def test_a_sweep_config_that_does_not_compose_fails_before_any_job(tmp_path: Path) -> None:
    """The sweeper leaves composing to the batched launcher, which composes every job first."""
    done = cli("study.run", *ARGS, "hydra/launcher=batched", "sim.horizn=5", f"paths.outputs={tmp_path}")
    assert done.returncode != 0 and "horizn" in done.stderr
    assert not (tmp_path / "runs").exists()


@contextmanager
def sweep_base(experiment: str) -> Iterator[tuple[Any, DictConfig, Any, list[str]]]:
    """(config loader, the sweep's base config, a Hydra context, the CLI overrides) of
    `python -m study.run -m +experiment=<experiment>`, inside a Hydra session."""
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.utils import setup_globals
    from hydra.types import HydraContext, RunMode

    from study.pipeline.config import hydra_session, register

    register()
    setup_globals()
    with hydra_session():
        loader = GlobalHydra.instance().config_loader()
        cli_overrides = [f"+experiment={experiment}", "paths.outputs=/tmp/never-written"]
        base = loader.load_configuration("config", overrides=cli_overrides, run_mode=RunMode.MULTIRUN)
        yield loader, base, HydraContext(config_loader=loader, callbacks=None), cli_overrides  # type: ignore[arg-type]


EXPERIMENTS = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_sweeps_under_the_batched_launcher(experiment: str) -> None:
    """Each study sweep composes once and stacks its policies; hydra-joblib-launcher composed every
    job twice (the sweeper's check, then its own), most of a policy-aware smoke sweep's time."""
    with sweep_base(experiment) as (_, base, _, _):
        assert base.hydra.launcher._target_ == f"{BatchedLauncher.__module__}.{BatchedLauncher.__name__}"


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_each_defaults_tree_is_composed_once_and_every_job_gets_the_config_hydra_composes(
    experiment: str,
) -> None:
    """Jobs that differ only in plain values (a seed, a rate) are their tree's config with their
    values applied: the same config, override record and flags as Hydra's own composition."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from hydra_plugins.study_batched_launcher.compose import SweepComposer

    with sweep_base(experiment) as (loader, base, context, cli_overrides):
        params = base.hydra.sweeper.params
        swept = OverridesParser.create(config_loader=loader).parse_overrides(
            [f"{key}={value}" for key, value in params.items()]
        )
        # Two values of each swept key: every key at its first, each in turn at its second, all at it.
        firsts, seconds = [], []
        for o in swept:
            values = list(o.sweep_string_iterator())[:2] if o.is_sweep_override() else [o.get_value_string()]
            lines = [f"{o.get_key_element()}={v}" for v in values]
            firsts.append(lines[0])
            seconds.append(lines[-1])
        varied = [firsts[:i] + [seconds[i]] + firsts[i + 1 :] for i in range(len(swept))]
        jobs = [cli_overrides + job for job in (firsts, *varied, seconds)]
        composer = SweepComposer(context, base)
        derived = 0
        for overrides in jobs:
            trees = len(composer.composed)
            ours = composer.compose(overrides)
            if len(composer.composed) > trees:
                continue  # a tree composed anew: Hydra's composition itself
            derived += 1
            hydras = loader.load_sweep_config(base, overrides)
            assert OmegaConf.to_yaml(ours) == OmegaConf.to_yaml(hydras), overrides
            assert OmegaConf.is_struct(ours) and not OmegaConf.is_readonly(ours.hydra), overrides
    plain = [o for o in swept if o.is_sweep_override() and not loader.repository.group_exists(o.key_or_group)]
    assert derived >= len(plain)  # each swept plain key gave at least one job composed the cheap way


def test_the_parent_gets_each_jobs_placement_and_its_config_pickled() -> None:
    """`compose_jobs` (in a worker) hands the parent bytes that load into the config Hydra composes,
    beside the placement grouping reads; the parent never rebuilds a config."""
    import pickle

    from hydra.core.singleton import Singleton

    from hydra_plugins.study_batched_launcher.launcher import Placement, compose_jobs, job_groups

    with sweep_base("severity") as (loader, base, context, cli_overrides):
        jobs = [
            (num, [*cli_overrides, "+severity=tremor_1", f"metric={metric}", f"seed={seed}"])
            for num, (metric, seed) in enumerate([("knn", 0), ("knn", 1), ("length", 0), ("none", 1)])
        ]
        composed = compose_jobs(jobs, context, base, Singleton.get_state())
        for (num, overrides), job in zip(jobs, composed, strict=True):
            cfg = pickle.loads(job.config)
            hydras = loader.load_sweep_config(base, overrides)
            assert job.num == num == cfg.hydra.job.num and cfg.hydra.job.id == f"{cfg.hydra.job.name}_{num}"
            with open_dict(hydras):
                hydras.hydra.job.id, hydras.hydra.job.num = cfg.hydra.job.id, num
            assert OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(hydras), overrides
            assert job.placement == Placement.of(hydras) and job.placement.learner is None  # detect jobs
    assert job_groups([job.placement for job in composed], size=9, workers=2) == [[0, 2], [1, 3]]  # by pool


def test_a_config_whose_schema_class_was_defined_anew_pickles_with_that_class_by_name(monkeypatch) -> None:
    """Hydra's plugin scan runs a plugin module once more after `Singleton.set_state`, so the class
    of the `hydra.launcher` node is no longer the one its module holds: plain pickle refuses it,
    `pickled` names it, and the bytes load into the same config with the module's class."""
    import importlib.util
    import pickle

    from hydra.core.config_store import ConfigStore

    from hydra_plugins.study_batched_launcher.launcher import pickled

    name = "hydra_plugins.study_batched_launcher.config"
    module = importlib.import_module(name)
    with sweep_base("severity") as (loader, base, _, cli_overrides):
        cfg = loader.load_sweep_config(base, [*cli_overrides, "+severity=tremor_1", "metric=knn", "seed=0"])
    assert OmegaConf.get_type(cfg.hydra, "launcher") is module.BatchedLauncherConf
    with monkeypatch.context() as patch:
        patch.setattr(ConfigStore, "store", lambda *args, **kwargs: None)  # the scan's run, unregistered
        spec = importlib.util.find_spec(name)
        again = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(again)
    monkeypatch.setattr(module, "BatchedLauncherConf", again.BatchedLauncherConf)
    with pytest.raises(pickle.PicklingError, match="BatchedLauncherConf"):
        pickle.dumps(cfg)
    loaded = pickle.loads(pickled(cfg))
    assert OmegaConf.to_yaml(loaded) == OmegaConf.to_yaml(cfg)
    assert OmegaConf.get_type(loaded.hydra, "launcher") is again.BatchedLauncherConf


def _kill_first_group(outputs: Path, sweep: subprocess.Popen[str], timeout_s: float = 120) -> bool:
    """SIGKILL the task of the first submitit group to start (its controller's pid names its files in
    `.submitit/`, its one child is the group's process), as a node failure or the OOM killer would."""
    import os
    import signal
    import time

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and sweep.poll() is None:
        for submitted in sorted((outputs / ".submitit").glob("*_submitted.pkl")):
            pid = submitted.name.split("_")[0]
            children = Path(f"/proc/{pid}/task/{pid}/children")
            pids = children.read_text().split() if children.exists() else []
            if pids:
                os.kill(int(pids[0]), signal.SIGKILL)
                return True
        time.sleep(0.02)
    return False


def test_submitit_groups_give_the_local_launchers_results_and_a_killed_group_resumes(
    sweeps, tmp_path: Path
) -> None:
    """`hydra.launcher.executor=submitit_local`: each group a real process (its config pickled by
    submitit), one killed mid-sweep; the sweep fails naming the fix, the same command resumes it,
    and the table equals the loky launcher's."""
    import sys

    from .conftest import ENV, PROJECT_ROOT

    batched, _, _ = sweeps
    command = [sys.executable, "-m", "study.run", *ARGS, "hydra/launcher=batched"]
    command += ["hydra.launcher.executor=submitit_local", f"paths.outputs={tmp_path}"]
    sweep = subprocess.Popen(
        command, cwd=PROJECT_ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    killed = _kill_first_group(tmp_path, sweep)
    output, _ = sweep.communicate(timeout=600)
    assert killed and sweep.returncode != 0, output
    assert "1 of 3 job group(s) did not finish" in output and "run the same command again" in output
    finished = {p: p.stat().st_mtime_ns for p in (tmp_path / "runs").rglob("result.json")}
    assert len(finished) < 6
    again = subprocess.run(command, cwd=PROJECT_ROOT, env=ENV, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert all(p.stat().st_mtime_ns == mtime for p, mtime in finished.items())  # finished jobs skipped
    assert len(list((tmp_path / "runs").rglob("result.json"))) == 6
    ours, theirs = (pd.read_parquet(o / "results.parquet").sort_values("path") for o in (tmp_path, batched))
    columns = [c for c in theirs.columns if c not in EXECUTION]
    pd.testing.assert_frame_equal(
        ours[columns].reset_index(drop=True), theirs[columns].reset_index(drop=True)
    )


def test_an_unknown_executor_is_refused_with_the_choices() -> None:
    with pytest.raises(
        ValueError, match="hydra.launcher.executor='ray' is out of range: allowed loky, submitit_local"
    ):
        BatchedLauncher(executor="ray")
