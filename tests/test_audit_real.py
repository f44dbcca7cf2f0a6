"""Audits of real files nobody here wrote: robosuite 1.4.1's demonstrations, from its wheel on PyPI.

The wheel (193 MB) ships `robosuite/models/assets/demonstrations/*/demo.hdf5`:
lift (3 demos, 560 KB) and two-arm handover (7 demos, 5 MB), raw robosuite files
with `states` and `actions` but no `obs/` group. It is downloaded once with pip
into $DEMO_AUDIT_CACHE (default ~/.cache/demo-audit) and read from the zip; no
install. Without network the fixture fails with how to put the wheel there by hand.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
from hydra.core.utils import JobReturn, JobStatus
from omegaconf import OmegaConf

from study.atomic import atomic_path
from study.audit import columns
from study.audit.app import build_members
from study.audit.config import OFFLINE_METRICS, DatasetConfig, ExportConfig, LabelsConfig
from study.audit.job import AuditSpec, load_dataset, run_audit
from study.audit.labels import read_labels
from study.audit.sweep import AuditSweep
from study.checks import ConfigError
from study.data.formats import DatasetError, Episodes, filter_keys, read_episodes
from study.export import PoolExportConfig
from study.metrics import metric_named
from study.pipeline.layout import AUDIT_RESULT, CURATED, KEEP_LIST, RANK_CORRELATIONS, RECORDING, SCORES
from study.recording import RerunConfig
from tests.test_audit import cli
from tests.test_recording import column, read

CACHE = Path(os.environ.get("DEMO_AUDIT_CACHE", Path.home() / ".cache" / "demo-audit"))
WHEEL = "robosuite-1.4.1-py3-none-any.whl"
DEMOS = {
    "lift": "robosuite/models/assets/demonstrations/lift/demo.hdf5",
    "handover": "robosuite/models/assets/demonstrations/handover/panda_panda/demo.hdf5",
}


@pytest.fixture(scope="session")
def robosuite() -> dict[str, Path]:
    """lift and handover demo.hdf5 from the robosuite 1.4.1 wheel, downloaded at most once per cache."""
    wheel = CACHE / "wheels" / WHEEL
    if not wheel.is_file():
        pip = [
            sys.executable,
            "-m",
            "pip",
            "download",
            "--no-deps",
            "robosuite==1.4.1",
            "-d",
            str(wheel.parent),
        ]
        done = subprocess.run(pip, capture_output=True, text=True, timeout=900)
        if done.returncode != 0 or not wheel.is_file():
            pytest.fail(
                f"could not download the robosuite 1.4.1 wheel (193 MB) into {wheel.parent}: "
                f"{done.stderr[-1500:]}\nrun `{' '.join(pip)}` where PyPI is reachable "
                "(or set DEMO_AUDIT_CACHE to a folder holding wheels/" + WHEEL + ")"
            )
    out = {}
    with zipfile.ZipFile(wheel) as archive:
        for name, member in DEMOS.items():
            target = CACHE / "robosuite-1.4.1" / name / "demo.hdf5"
            if not target.is_file() or target.stat().st_size != archive.getinfo(member).file_size:
                with archive.open(member) as source, atomic_path(target) as tmp:
                    tmp.write_bytes(source.read())
            out[name] = target
    return out


def _copy(robosuite: dict[str, Path], name: str, where: Path) -> Path:
    path = where / f"{name}.hdf5"
    shutil.copyfile(robosuite[name], path)
    return path


def _spec(path: Path, out: Path, metric: str = "length", **export: object) -> AuditSpec:
    return AuditSpec(
        dataset=DatasetConfig(format="robomimic", path=str(path), state="states", keep_fraction=1.0),
        metric_name=metric,
        metric=metric_named(metric),
        export=ExportConfig(**export),
        rerun=RerunConfig(mode="off"),
        out_dir=out,
    )


def test_a_file_without_obs_says_what_it_has_and_reads_with_state_states(robosuite: dict[str, Path]) -> None:
    with pytest.raises(DatasetError) as raised:
        read_episodes("robomimic", robosuite["lift"])
    message = str(raised.value)
    for part in ("episode demo_1", "no obs group", "this demo has: actions, states", "dataset.state=states"):
        assert part in message, message
    with h5py.File(robosuite["lift"], "r") as f:
        truth = {k: (f[f"data/{k}/states"][()], f[f"data/{k}/actions"][()]) for k in f["data"]}
    for state in ("states", ["states"]):
        episodes = read_episodes("robomimic", robosuite["lift"], state=state)
        assert episodes.ids == ("demo_1", "demo_2", "demo_3") and episodes.state_features == ("states",)
        for name, s, a in zip(episodes.ids, episodes.states, episodes.actions, strict=True):
            np.testing.assert_array_equal(s, truth[name][0])
            np.testing.assert_array_equal(a, truth[name][1])
    assert episodes.fps is None, "lift's env_info records no control_freq"
    assert read_episodes("robomimic", robosuite["handover"], state="states").fps == 20.0


def test_the_audit_mask_keeps_robomimics_validation_split(robosuite: dict[str, Path], tmp_path: Path) -> None:
    """robomimic (train_utils.load_data_for_training) asserts the train key and the valid key are disjoint."""
    path = _copy(robosuite, "handover", tmp_path)
    splits = {
        "train": [f"demo_{i}" for i in range(5)],
        "valid": ["demo_5", "demo_6"],
        "better_train": ["demo_0", "demo_2", "demo_5"],
        "better_valid": ["demo_1"],
    }
    with h5py.File(path, "a") as f:
        for key, demos in splits.items():
            f.create_dataset(f"mask/{key}", data=np.array(demos, dtype="S"))
    result = run_audit(_spec(path, tmp_path / "out"), load_dataset(_spec(path, tmp_path).dataset))
    assert (tmp_path / "out" / KEEP_LIST).read_text().split() == [f"demo_{i}" for i in range(7)]
    with h5py.File(result["exports"]["filter_key_file"], "r") as f:  # robomimic's get_demos_for_filter_key
        masks = {k: [e.decode("utf-8") for e in np.array(f[f"mask/{k}"][:])] for k in f["mask"]}
    assert set(masks["audit_length"]).isdisjoint(masks["valid"]) and masks["audit_length"] == splits["train"]
    assert masks["audit_length_better_train"] == ["demo_0", "demo_2", "demo_5"]
    assert set(masks["audit_length_better_train"]).isdisjoint(masks["better_valid"])
    assert result["exports"]["split_keys"] == ["mask/audit_length_better_train", "mask/audit_length_train"]
    assert result["exports"]["left_to_validation"] == {"length": 2}


def test_metric_all_scores_every_offline_metric_into_one_table(
    compose, robosuite: dict[str, Path], tmp_path: Path
) -> None:
    path = _copy(robosuite, "lift", tmp_path)
    cheap = ["metric.members.bc_loss.folds=3", "metric.members.bc_loss.training.epochs=2"]
    cfg = compose("metric=all", f"dataset.path={path}", "dataset.fps=20", *cheap, config_name="audit")
    dataset = DatasetConfig(format="robomimic", path=str(path), state="states", fps=20.0, keep_fraction=0.6)
    episodes = load_dataset(dataset)
    spec = AuditSpec(
        dataset=dataset,
        metric_name="all",
        metric=None,
        members=build_members(cfg, path),
        export=ExportConfig(copy_to=str(tmp_path / CURATED)),
        rerun=RerunConfig(mode="save"),
        out_dir=tmp_path / "all",
    )
    result = run_audit(spec, episodes)
    table = pd.read_csv(tmp_path / "all" / SCORES)
    assert result["metrics"] == list(OFFLINE_METRICS) and len(OFFLINE_METRICS) == 11
    assert list(table["episode_id"]) == ["demo_1", "demo_2", "demo_3"]
    assert list(table["length"]) == [482, 510, 392], "the score of each metric, per episode"
    for m in OFFLINE_METRICS:
        assert list(table[f"{m}_rank"]) == list(table[m].rank(ascending=False, method="first").astype(int))
        assert sorted(table.loc[~table[f"{m}_kept"], "episode_id"]) == result["per_metric"][m]["dropped"]
    assert list(table["n_drop"]) == list((~table[[f"{m}_kept" for m in OFFLINE_METRICS]]).sum(axis=1))
    rho = pd.read_csv(tmp_path / "all" / RANK_CORRELATIONS, index_col="metric")
    expected = table[list(OFFLINE_METRICS)].rank().corr()  # Spearman, computed apart from the audit
    np.testing.assert_allclose(rho.loc[list(OFFLINE_METRICS), list(OFFLINE_METRICS)], expected, atol=1e-12)
    assert result["rank_correlation"]["knn"]["length"] == pytest.approx(expected.loc["knn", "length"])
    tied = [m for m in OFFLINE_METRICS if table[m].nunique() == 1]  # e.g. gripper timing: none reopens
    assert all(result["rank_correlation"][m]["knn"] is None for m in tied)  # no correlation of id order
    masks = filter_keys(tmp_path / CURATED)
    assert {f"audit_{m}" for m in OFFLINE_METRICS} <= set(masks), "one curated copy, one mask per metric"
    assert masks["audit_length"] == ["demo_1", "demo_2"]
    assert result["per_metric"]["smoothness"]["reads"] == {
        "ee_columns": [0, 1, 2],
        "ee_names": ["states[0]", "states[1]", "states[2]"],
    }
    # and a member whose scores all tie is named: its drops would be by episode order
    assert [w.split(" ")[0] for w in result["warnings"]] == ["smoothness", "ensemble", *tied]
    assert all("ranks nothing: all 3 episodes tie" in w for w in result["warnings"][2:])
    chunks, _ = read(tmp_path / "all" / RECORDING)
    assert column(chunks["dataset"], "state_features") == ["states"]
    assert column(chunks["dataset"], "action_features") == ["actions"]
    assert result["dataset"]["state"] == ["states"] and result["dataset"]["action"] == ["actions"]
    assert result["dataset"]["action_columns"] == [f"actions[{i}]" for i in range(7)]


def test_smoothness_warns_only_when_no_state_name_says_end_effector() -> None:
    def episodes(features: tuple[str, ...], names: tuple[str, ...]) -> Episodes:
        states = (np.zeros((4, len(names))),)
        return Episodes(
            Path("x"),
            "lerobot",
            ("0",),
            (0,),
            states,
            (np.zeros((4, 1)),),
            features,
            ("action",),
            ("a",),
            10.0,
            names,
        )

    smooth = metric_named("smoothness", rate_hz=10.0)
    joints = episodes(("observation.state",), ("shoulder_pan.pos", "elbow.pos", "wrist.pos"))
    [warning] = columns.warnings("smoothness", smooth, joints)
    assert "[0, 1, 2] (shoulder_pan.pos, elbow.pos, wrist.pos)" in warning and "metric.ee_columns" in warning
    assert columns.warnings("length", metric_named("length"), joints) == []
    for features, names in (
        (
            ("obs/robot0_eef_pos",),
            ("obs/robot0_eef_pos[0]", "obs/robot0_eef_pos[1]", "obs/robot0_eef_pos[2]"),
        ),
        (("observation.state",), ("ee.x", "ee.y", "ee.z")),
        (("state",), ("ee_pos_x", "ee_pos_y", "ee_pos_z")),
    ):
        assert columns.warnings("smoothness", smooth, episodes(features, names)) == [], names


def test_read_only_in_place_fails_before_scoring_and_writes_nothing(
    robosuite: dict[str, Path], tmp_path: Path
) -> None:
    path = _copy(robosuite, "lift", tmp_path)
    path.chmod(stat.S_IRUSR | stat.S_IRGRP)
    spec = _spec(path, tmp_path / "out", robomimic="in_place")
    with pytest.raises(DatasetError, match=r"in_place, but the file is read-only; make it writable"):
        run_audit(spec, load_dataset(spec.dataset))
    assert not (tmp_path / "out").exists()


def test_small_config_mistakes_are_clear(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"dataset\.path=''"):
        DatasetConfig(format="lerobot", path="")
    for bad in ({"formats": []}, {"formats": ["bogus"]}, {"episodes_per_file": 0}, {"chunks_size": 0}):
        with pytest.raises(ConfigError, match=rf"export\.{next(iter(bad))}="):
            PoolExportConfig(**bad)
    with h5py.File(tmp_path / "f.hdf5", "w") as f:
        for i, n in enumerate((3, 4, 5)):
            f.create_dataset(f"data/demo_{i}/obs/eef_pos", data=np.ones((n, 3)) * i)
            f.create_dataset(f"data/demo_{i}/actions", data=np.zeros((n, 2)))
        f.create_dataset("mask/train", data=np.array([b"demo_0", b"demo_1"]))
        f.create_dataset("mask/valid", data=np.array([], dtype="S6"))
    episodes = read_episodes("robomimic", tmp_path / "f.hdf5")
    with pytest.raises(DatasetError, match=r"mask/valid lists no demos.*non-empty keys: train"):
        read_labels(LabelsConfig(source="filter_keys", keys=["train", "valid"], positive=["train"]), episodes)


def test_a_sweep_runs_every_audit_into_one_curated_copy(robosuite: dict[str, Path], tmp_path: Path) -> None:
    """One failing job does not stop the sweep, which exits 1 after the others have written their masks."""
    path = _copy(robosuite, "lift", tmp_path)
    outputs = tmp_path / "out"
    args = ["dataset.format=robomimic", f"dataset.path={path}", "dataset.state=states", "rerun=off"]
    done = cli(
        "study.audit", "-m", *args, "metric=length,oracle,entropy", f"paths.outputs={outputs}", cwd=tmp_path
    )
    assert done.returncode == 1, done.stdout + done.stderr
    assert "metric=oracle: metric=oracle is not an audit metric" in done.stderr
    assert "1 of the 3 audits of this sweep failed" in done.stdout + done.stderr
    (folder,) = (outputs / "audit").glob("lift-*")  # the readable name and the path's hash
    assert sorted(p.name for p in folder.iterdir()) == [CURATED, "entropy", "length", "multirun.yaml"]
    for metric in ("length", "entropy"):
        result = json.loads((folder / metric / AUDIT_RESULT).read_text())
        assert result["exports"]["filter_key_file"] == str(folder / CURATED)
        assert not (folder / metric / CURATED).exists()
    masks = filter_keys(folder / CURATED)
    assert masks["audit_length"] == ["demo_1", "demo_2"], "the longest 80% of 3 demos: 2"
    assert masks["audit_entropy"] == (folder / "entropy" / KEEP_LIST).read_text().split()


def test_a_sweep_in_which_every_audit_fails_leaves_nothing(tmp_path: Path) -> None:
    """Hydra writes multirun.yaml before the first job: the callback removes it, or puts back the old one."""
    outputs = tmp_path / "out"
    sweep_dir = outputs / "audit" / "lift"
    config = OmegaConf.create({"hydra": {"sweep": {"dir": str(sweep_dir)}}})
    failed = JobReturn(status=JobStatus.FAILED, _return_value=None)
    rejected = JobReturn(status=JobStatus.COMPLETED, _return_value="failed")
    for earlier in (None, b"an earlier sweep"):
        if earlier is not None:
            sweep_dir.mkdir(parents=True)
            (sweep_dir / "multirun.yaml").write_bytes(earlier)
        callback = AuditSweep(str(outputs))
        callback.on_multirun_start(config)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        (sweep_dir / "multirun.yaml").write_text("this sweep")  # what Hydra's sweeper does
        for job in (rejected, failed):
            callback.on_job_end(config, job)
        with pytest.raises(SystemExit) as exited:
            callback.on_multirun_end(config)
        assert exited.value.code == 1
        if earlier is None:
            assert not outputs.exists()
        else:
            assert (sweep_dir / "multirun.yaml").read_bytes() == earlier
