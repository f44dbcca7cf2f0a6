"""The job's Rerun recording: complete, verifiable, faithful to the job, written atomically."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

import study.recording.stream as recording
import study.recording.viewer as viewer
from study.data.defects import DefectParams, RegimeConfig, make_dataset
from study.data.demos import Dataset
from study.evaluate import EvalConfig, Rollouts, eval_episodes, evaluate
from study.recording import RerunConfig
from study.sim.env import ACTION_DIM, SimConfig
from study.testbed import NumpyTestbed

SUBTLE = RegimeConfig("subtle", ["action_noise", "tremor", "truncation", "detour"], 0.4)
STRUCTURAL = RegimeConfig("structural", ["early_release"], 0.4)
N_DEMOS, N_ROLLOUTS, N_STEPS = 20, 6, 40
JOB = "subtle_knn_seed1"


def fake_table(dataset: Dataset, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    ids = dataset.ids
    table = pd.DataFrame({"demo_id": ids, "score": rng.normal(size=len(ids))})
    table = table.sort_values("score", ascending=False, kind="mergesort").reset_index(drop=True)
    table["rank"] = np.arange(1, len(table) + 1)
    table["kept"] = table["rank"] <= int(0.6 * len(table))
    table["defect"] = dataset.labels.defects(list(table["demo_id"]))
    kept = list(table.loc[table["kept"], "demo_id"])
    table["trained"] = table["demo_id"].isin(kept[::2])
    return table


def make_rollouts(env: NumpyTestbed, n: int) -> Rollouts:
    out = evaluate(env, lambda obs: np.zeros((len(obs), ACTION_DIM)), *eval_episodes(env, 1, n, EvalConfig()))
    # A do-nothing policy never succeeds; give the flags a pattern the recording has to reproduce.
    return dataclasses.replace(out, success=np.array([i % 3 == 0 for i in range(n)]))


@pytest.fixture(scope="module")
def job_inputs() -> dict:
    testbed = NumpyTestbed(SimConfig())
    dataset = make_dataset(SUBTLE, DefectParams(), testbed, N_DEMOS, seed=1)
    return {
        "job": JOB,
        "testbed": testbed,
        "dataset": dataset,
        "table": fake_table(dataset),
        "losses": np.exp(-np.arange(N_STEPS) / 10.0),
        "rollouts": make_rollouts(testbed, N_ROLLOUTS),
    }


def read(path: Path) -> tuple[dict[str, list], RrdReader]:
    """Chunks of the recording grouped by entity path (leading '/' dropped)."""
    reader = RrdReader(path)
    chunks: dict[str, list] = defaultdict(list)
    for chunk in reader.stream():
        chunks[chunk.entity_path.lstrip("/")].append(chunk)
    return chunks, reader


def column(chunks: list, name: str) -> list:
    """All values of one column across an entity's chunks (first instance of each row)."""
    values = []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if name in batch.schema.names:
            for cell in batch.column(name).to_pylist():
                values.append(cell[0] if isinstance(cell, list) and len(cell) == 1 else cell)
    return values


def index(chunks: list, timeline: str) -> list[int]:
    out = []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if timeline in batch.schema.names:
            out.extend(batch.column(timeline).to_pylist())
    return out


@pytest.fixture(scope="module")
def saved(
    tmp_path_factory: pytest.TempPathFactory, job_inputs: dict
) -> tuple[Path, dict[str, list], RrdReader]:
    path = tmp_path_factory.mktemp("rec") / "recording.rrd"
    recording.write_recording(path, caps=RerunConfig("save", 100, N_ROLLOUTS - 2), **job_inputs)
    chunks, reader = read(path)
    return path, chunks, reader


def test_file_verifies_with_the_rerun_cli(saved: tuple) -> None:
    path = saved[0]
    cli = Path(sys.executable).parent / "rerun"
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    done = subprocess.run([str(cli), "rrd", "verify", str(path)], env=env, capture_output=True, timeout=60)
    assert done.returncode == 0, done.stderr.decode()[-2000:]
    assert not list(path.parent.glob("*.part")), "the temporary file must be gone"


def test_recording_and_application_ids(saved: tuple) -> None:
    _, _, reader = saved
    [rec] = reader.recordings()
    assert rec.recording_id == JOB
    assert rec.application_id == "demo-audit_subtle_knn_seed1"
    assert "/" not in rec.application_id
    assert reader.blueprints(), "a default blueprint must be stored with the recording"


def test_default_blueprint_has_scene_series_and_table_views(saved: tuple) -> None:
    _, _, reader = saved
    [blueprint] = reader.blueprints()
    assert blueprint.application_id == reader.recordings()[0].application_id
    kinds = []
    for chunk in reader.stream(store=blueprint):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            kinds += [v[0] for v in batch.column("ViewBlueprint:class_identifier").to_pylist()]
    assert kinds.count("3D") == 2  # dataset and rollouts
    assert {"TimeSeries", "Dataframe", "TextDocument"} <= set(kinds)


def test_one_path_per_demo_and_defect_marks_only_on_defective(saved: tuple, job_inputs: dict) -> None:
    _, chunks, _ = saved
    dataset: Dataset = job_inputs["dataset"]
    ids = set(dataset.ids)
    assert {p.split("/")[1] for p in chunks if p.startswith("demos/") and p.endswith("/ee")} == ids
    assert {p.split("/")[1] for p in chunks if p.startswith("demos/") and p.endswith("/object")} == ids
    marked = {p.split("/")[1] for p in chunks if p.startswith("demos/") and p.split("/")[2:3] == ["defect"]}
    defective = {i for i in ids if not dataset.labels[i].is_clean}
    assert defective and defective != ids, "the fixture needs both clean and defective demos"
    assert marked == defective
    for demo in dataset.demos:
        strips = column(chunks[f"demos/{demo.demo_id}/ee"], "LineStrips3D:strips")
        np.testing.assert_allclose(np.array(strips[0]), demo.states[:, 0:3], atol=1e-6)


def test_defect_range_is_marked_on_path_and_series(saved: tuple, job_inputs: dict) -> None:
    _, chunks, _ = saved
    dataset: Dataset = job_inputs["dataset"]
    for demo in dataset.demos:
        label = dataset.labels[demo.demo_id]
        if label.is_clean:
            continue
        base = f"demos/{demo.demo_id}"
        steps = index(chunks[f"{base}/defect/steps"], "step")
        if label.defect == "truncation":
            assert steps == [demo.length - 1] and demo.length == label.start  # marked at the cut
        else:
            assert steps == list(range(label.start, min(label.stop, demo.length)))
        [dots] = column(chunks[f"{base}/defect"], "Points3D:positions")
        dots = np.array(dots).reshape(-1, 3)
        np.testing.assert_allclose(dots[0], demo.states[steps[0], 0:3], atol=1e-6)  # the onset comes first
        on_path = np.abs(dots[:, None, :] - demo.states[steps, None, 0:3].transpose(1, 0, 2)).max(-1).min(-1)
        assert on_path.max() < 1e-6, "every dot sits on the ee path within the affected steps"
        assert 1 <= len(dots) <= recording.MAX_DOTS + 1
        assert column(chunks[f"{base}/ee"], "defect") == [label.defect]


def test_early_release_moment_is_marked(tmp_path: Path, job_inputs: dict) -> None:
    sim = job_inputs["testbed"]
    dataset = make_dataset(STRUCTURAL, DefectParams(), sim, N_DEMOS, seed=1)
    path = tmp_path / "structural.rrd"
    inputs = {
        **job_inputs,
        "dataset": dataset,
        "table": fake_table(dataset),
        "job": "structural_oracle_seed1",
    }
    recording.write_recording(path, caps=RerunConfig("save", 100, 2), **inputs)
    chunks, reader = read(path)
    assert reader.recordings()[0].application_id == "demo-audit_structural_oracle_seed1"
    released = [d for d in dataset.demos if dataset.labels[d.demo_id].defect == "early_release"]
    assert released
    for demo in released:
        label = dataset.labels[demo.demo_id]
        [dots] = column(chunks[f"demos/{demo.demo_id}/defect"], "Points3D:positions")
        np.testing.assert_allclose(np.array(dots).reshape(-1, 3)[0], demo.states[label.start, 0:3], atol=1e-6)
        [texts] = column(chunks[f"demos/{demo.demo_id}/defect"], "Points3D:labels")
        texts = texts if isinstance(texts, list) else [texts]
        assert texts[0] == f"early_release @ step {label.start}..{demo.length - 1}"


def test_curation_colours_and_score_table(saved: tuple, job_inputs: dict) -> None:
    _, chunks, _ = saved
    table: pd.DataFrame = job_inputs["table"]
    expect = {
        "trained": recording._status_color(True, True),
        "kept": recording._status_color(True, False),
        "dropped": recording._status_color(False, False),
    }
    assert len({tuple(c) for c in expect.values()}) == 3
    for row in table.itertuples(index=False):
        status = "trained" if row.trained else "kept" if row.kept else "dropped"
        [packed] = column(chunks[f"demos/{row.demo_id}/ee"], "LineStrips3D:colors")
        r, g, b, a = expect[status].tolist()
        assert packed == (r << 24) | (g << 16) | (b << 8) | a, (row.demo_id, status)
        meta = chunks[f"demos/{row.demo_id}/ee"]
        assert column(meta, "kept") == [row.kept] and column(meta, "trained") == [row.trained]
        assert column(meta, "rank") == [row.rank]
    scores = chunks["curation/scores"]
    assert index(scores, "rank") == list(range(1, len(table) + 1))
    by_rank = table.sort_values("rank")
    assert column(scores, "demo_id") == list(by_rank["demo_id"])
    np.testing.assert_allclose(column(scores, "score"), by_rank["score"])
    assert column(scores, "kept") == list(by_rank["kept"])
    [markdown] = column(chunks["curation/table"], "TextDocument:text")
    assert markdown.count("\n| ") == len(table)


def test_rollouts_capped_with_their_success_flags(saved: tuple, job_inputs: dict) -> None:
    _, chunks, _ = saved
    rollouts: Rollouts = job_inputs["rollouts"]
    logged = sorted(int(p.split("/")[1]) for p in chunks if p.startswith("rollouts/") and p.count("/") == 1)
    assert logged == list(range(N_ROLLOUTS - 2))
    for i in logged:
        assert column(chunks[f"rollouts/{i}"], "success") == [bool(rollouts.success[i])]
        [strip] = column(chunks[f"rollouts/{i}/ee"], "LineStrips3D:strips")
        np.testing.assert_allclose(np.array(strip), rollouts.states[i, :, 0:3], atol=1e-6)
    assert f"rollouts/{N_ROLLOUTS - 2}/ee" not in chunks
    assert column(chunks["eval/success"], "success") == [bool(s) for s in rollouts.success]


def test_training_loss_and_series_on_their_timelines(saved: tuple, job_inputs: dict) -> None:
    _, chunks, _ = saved
    loss = chunks["train/loss"]
    assert index(loss, "train_step") == list(range(N_STEPS))
    np.testing.assert_allclose(column(loss, "Scalars:scalars"), job_inputs["losses"])
    demo = job_inputs["dataset"].demos[0]
    actions = chunks[f"demos/{demo.demo_id}/action"]
    assert index(actions, "step") == list(range(demo.length))
    values = [v for v in column(actions, "Scalars:scalars") if v is not None]
    np.testing.assert_allclose(np.array(values), demo.actions, atol=1e-6)
    grip = [v for v in column(chunks[f"demos/{demo.demo_id}/gripper"], "Scalars:scalars") if v is not None]
    np.testing.assert_allclose(grip, demo.states[:, 6], atol=1e-6)
    assert all(c.is_static for c in chunks["scene/goal"]) and all(c.is_static for c in chunks["scene/table"])


def test_max_demos_caps_the_logged_paths(tmp_path: Path, job_inputs: dict) -> None:
    path = tmp_path / "capped.rrd"
    recording.write_recording(path, caps=RerunConfig("save", 5, 0), **job_inputs)
    chunks, _ = read(path)
    ee = sorted(p.split("/")[1] for p in chunks if p.startswith("demos/") and p.endswith("/ee"))
    assert ee == job_inputs["dataset"].ids[:5]
    assert not [p for p in chunks if p.startswith("rollouts/")]
    assert len(column(chunks["curation/scores"], "demo_id")) == N_DEMOS, "the score table keeps every demo"


def test_failure_midway_leaves_no_file(
    tmp_path: Path, job_inputs: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "recording.rrd"
    path.write_bytes(b"previous recording")

    def boom(*_: object, **__: object) -> None:
        raise RuntimeError("killed while logging")

    monkeypatch.setattr(recording, "_log_training", boom)
    with pytest.raises(RuntimeError, match="killed while logging"):
        recording.write_recording(path, caps=RerunConfig("save", 100, 2), **job_inputs)
    assert path.read_bytes() == b"previous recording", "a failed write must not touch the existing file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["recording.rrd"], "no temporary file may remain"

    fresh = tmp_path / "fresh" / "recording.rrd"
    with pytest.raises(RuntimeError):
        recording.write_recording(fresh, caps=RerunConfig("save", 100, 2), **job_inputs)
    assert not fresh.exists() and not list(fresh.parent.iterdir())


def test_spawn_without_display_warns_and_still_saves(
    tmp_path: Path, job_inputs: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    started = []
    monkeypatch.setattr(viewer.subprocess, "Popen", lambda *a, **k: started.append(a))
    path = tmp_path / "recording.rrd"
    with pytest.warns(UserWarning, match="no display"):
        recording.write_recording(path, caps=RerunConfig("spawn", 3, 1), **job_inputs)
    assert path.stat().st_size > 0 and not started
    monkeypatch.setenv("DISPLAY", ":99")
    recording.write_recording(path, caps=RerunConfig("spawn", 3, 1), **job_inputs)
    assert started and started[0][0][-1] == str(path)


def test_a_recording_cut_short_by_a_full_disk_is_never_moved_into_place(
    tmp_path: Path, job_inputs: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Rerun's file sink does not raise when the disk fills: it logs, and the file ends early. What a
    full disk leaves is simulated by cutting the temporary file after the sink closes."""
    path = tmp_path / "recording.rrd"
    path.write_bytes(b"previous recording")
    disconnect = recording.rr.RecordingStream.disconnect

    def disk_full(rec: object) -> None:
        disconnect(rec)
        for part in tmp_path.glob("*.part"):
            part.write_bytes(part.read_bytes()[: part.stat().st_size // 2])

    monkeypatch.setattr(recording.rr.RecordingStream, "disconnect", disk_full)
    with pytest.raises(OSError, match="the recording came out incomplete") as err:
        recording.write_recording(path, caps=RerunConfig("save", 100, 2), **job_inputs)
    assert err.value.filename == str(path)
    assert path.read_bytes() == b"previous recording"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["recording.rrd"], "no temporary file may remain"
