"""Dataset formats: our files match the documented layouts, and the readers take files we did not write.

The spec facts below are typed from the formats' own documentation and code,
not imported from our writer: LeRobot v3.0 from lerobot's `datasets/utils.py`
(DEFAULT_DATA_PATH, DEFAULT_FEATURES, create_empty_dataset_info,
get_hf_features_from_features) and `dataset_metadata.py` (episode rows, the
tasks table); robomimic from its docs' "Dataset Structure" and filter keys.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from study.data.demos import CLEAN, Dataset
from study.data.formats import DatasetError, filter_keys, read_episodes, read_lerobot, read_robomimic
from study.data.formats.lerobot_write import FileLayout
from study.data.formats.pool import export_pool, label_masks, label_table
from study.sim.env import ACTION_DIM, STATE_DIM, SimConfig
from study.testbed import NumpyTestbed

# LeRobot v3.0, from lerobot/datasets/utils.py and dataset_metadata.py.
V3_DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
V3_EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
V3_INFO_KEYS = {
    "codebase_version",
    "robot_type",
    "total_episodes",
    "total_frames",
    "total_tasks",
    "chunks_size",
    "data_files_size_in_mb",
    "video_files_size_in_mb",
    "fps",
    "splits",
    "data_path",
    "video_path",
    "features",
}
V3_DEFAULT_FEATURES = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}
V3_EPISODE_COLUMNS = {
    "episode_index",
    "tasks",
    "length",
    "data/chunk_index",
    "data/file_index",
    "dataset_from_index",
    "dataset_to_index",
    "meta/episodes/chunk_index",
    "meta/episodes/file_index",
}
V3_STATS = {"min", "max", "mean", "std", "count"}
POOL = "pool"
EPISODES_PER_FILE, FILES_PER_CHUNK = 7, 2


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory, subtle_pool: Dataset) -> dict[str, Path]:
    """The 200-demo subtle pool in both formats: 7 episodes per file, 2 files per chunk."""
    out = tmp_path_factory.mktemp("export")
    layout = FileLayout(episodes_per_file=EPISODES_PER_FILE, chunks_size=FILES_PER_CHUNK)
    return export_pool(subtle_pool, out, POOL, NumpyTestbed(SimConfig()), ("lerobot", "robomimic"), layout)


# ---------------------------------------------------------------- LeRobot v3.0 layout


def test_lerobot_files_follow_the_v3_path_templates(exported: dict[str, Path], subtle_pool: Dataset) -> None:
    root = exported["lerobot"]
    for name in ("meta/info.json", "meta/stats.json", "meta/tasks.parquet"):
        assert (root / name).is_file(), name
    n_files = -(-len(subtle_pool.demos) // EPISODES_PER_FILE)
    expected = {V3_DATA_PATH.format(chunk_index=i // 2, file_index=i % 2) for i in range(n_files)}
    found = {str(p.relative_to(root)) for p in (root / "data").rglob("*.parquet")}
    assert found == expected
    assert len({p.parent for p in (root / "data").rglob("*.parquet")}) > 1, "several chunks"
    assert (root / V3_EPISODES_PATH.format(chunk_index=0, file_index=0)).is_file()


def test_lerobot_info_json_has_the_v3_keys_and_default_features(exported: dict[str, Path]) -> None:
    info = json.loads((exported["lerobot"] / "meta/info.json").read_text())
    assert V3_INFO_KEYS <= set(info)
    assert info["codebase_version"] == "v3.0"
    assert info["data_path"] == V3_DATA_PATH
    assert info["fps"] == 20 and isinstance(info["fps"], int)
    assert info["chunks_size"] == FILES_PER_CHUNK
    assert info["total_episodes"] == 200 and info["total_tasks"] == 1
    assert info["splits"] == {"train": "0:200"}
    for name, dtype in V3_DEFAULT_FEATURES.items():
        assert info["features"][name] == {"dtype": dtype, "shape": [1], "names": None}
    state, action = info["features"]["observation.state"], info["features"]["action"]
    assert state["shape"] == [STATE_DIM] and action["shape"] == [ACTION_DIM]
    assert np.dtype(state["dtype"]).kind == "f" and len(state["names"]) == STATE_DIM


def test_lerobot_data_files_hold_several_episodes_with_the_v3_columns(exported: dict[str, Path]) -> None:
    root = exported["lerobot"]
    info = json.loads((root / "meta/info.json").read_text())
    frames = []
    for path in sorted((root / "data").rglob("*.parquet")):
        table = pq.read_table(path)
        schema = table.schema
        for name, dtype in V3_DEFAULT_FEATURES.items():
            assert schema.field(name).type == pa.from_numpy_dtype(np.dtype(dtype)), name
        # datasets.Sequence(length=k) of a (k,) feature is a fixed-size list column
        assert schema.field("observation.state").type == pa.list_(pa.float64(), STATE_DIM)
        assert schema.field("action").type == pa.list_(pa.float64(), ACTION_DIM)
        assert len(set(table["episode_index"].to_pylist())) > 1, "several episodes per file"
        frames.append(table.select(["episode_index", "frame_index", "index", "timestamp"]).to_pandas())
    frames = pd.concat(frames, ignore_index=True)
    assert list(frames["index"]) == list(range(info["total_frames"])), "index counts frames over the dataset"
    assert (frames.groupby("episode_index")["frame_index"].min() == 0).all()
    np.testing.assert_allclose(frames["timestamp"], frames["frame_index"] / info["fps"], rtol=1e-6)


def test_lerobot_episode_rows_locate_every_frame(exported: dict[str, Path], subtle_pool: Dataset) -> None:
    root = exported["lerobot"]
    info = json.loads((root / "meta/info.json").read_text())
    meta = pd.concat([pd.read_parquet(p) for p in sorted((root / "meta/episodes").rglob("*.parquet"))])
    assert V3_EPISODE_COLUMNS <= set(meta.columns)
    assert {"stats/observation.state/mean", "stats/action/std"} <= set(meta.columns)
    assert list(meta["episode_index"]) == list(range(200))
    assert (meta["dataset_to_index"] - meta["dataset_from_index"] == meta["length"]).all()
    assert meta["length"].sum() == info["total_frames"]
    demos = sorted(subtle_pool.demos, key=lambda d: d.demo_id)
    for row in meta.to_dict("records"):
        place = {"chunk_index": row["data/chunk_index"], "file_index": row["data/file_index"]}
        table = pq.read_table(root / info["data_path"].format(**place)).to_pandas()
        rows = table[table["episode_index"] == row["episode_index"]]
        assert list(rows["index"]) == list(range(row["dataset_from_index"], row["dataset_to_index"]))
        np.testing.assert_array_equal(np.stack(rows["action"]), demos[row["episode_index"]].actions)
        assert list(row["tasks"]) == [pd.read_parquet(root / "meta/tasks.parquet").index[0]]


def test_lerobot_tasks_table_and_stats(exported: dict[str, Path], subtle_pool: Dataset) -> None:
    root = exported["lerobot"]
    tasks = pd.read_parquet(root / "meta/tasks.parquet")
    assert tasks.index.name == "task" and list(tasks["task_index"]) == [0]
    stats = json.loads((root / "meta/stats.json").read_text())
    info = json.loads((root / "meta/info.json").read_text())
    assert set(stats) == set(info["features"])
    for name, values in stats.items():
        assert set(values) == V3_STATS, name
        assert len(values["mean"]) == info["features"][name]["shape"][0]
    every = np.concatenate([d.states for d in subtle_pool.demos])
    np.testing.assert_allclose(stats["observation.state"]["mean"], every.mean(axis=0))
    assert stats["action"]["count"] == [len(every)]


def test_lerobot_round_trip_is_exact(exported: dict[str, Path], subtle_pool: Dataset) -> None:
    episodes = read_lerobot(exported["lerobot"])
    demos = sorted(subtle_pool.demos, key=lambda d: d.demo_id)
    assert episodes.ids == tuple(str(i) for i in range(len(demos))) and episodes.fps == 20.0
    for demo, states, actions in zip(demos, episodes.states, episodes.actions, strict=True):
        np.testing.assert_array_equal(states, demo.states)
        np.testing.assert_array_equal(actions, demo.actions)


def _lerobot_like(root: Path) -> dict[str, np.ndarray]:
    """A v3.0 dataset written the way lerobot's recorder writes one, without our writer: float32
    variable-length list columns, a scalar (1,) feature, a video feature with no parquet column,
    episode metadata split over two files, three episodes in two data files of one chunk."""
    rng = np.random.default_rng(0)
    lengths, file_of = [5, 3, 4], [0, 0, 1]
    data = {
        "state": [rng.normal(size=(n, 6)).astype(np.float32) for n in lengths],
        "speed": [rng.normal(size=n).astype(np.float32) for n in lengths],
        "action": [rng.normal(size=(n, 6)).astype(np.float32) for n in lengths],
    }
    features = {
        "observation.state": {
            "dtype": "float32",
            "shape": [6],
            "names": {"motors": [f"m{i}" for i in range(6)]},
        },
        "observation.speed": {"dtype": "float32", "shape": [1], "names": None},
        "observation.images.front": {
            "dtype": "video",
            "shape": [48, 64, 3],
            "names": ["height", "width", "c"],
        },
        "action": {"dtype": "float32", "shape": [6], "names": [f"j{i}" for i in range(6)]},
        **{k: {"dtype": v, "shape": [1], "names": None} for k, v in V3_DEFAULT_FEATURES.items()},
    }
    info = {
        "codebase_version": "v3.0",
        "robot_type": "so101_follower",
        "total_episodes": 3,
        "total_frames": sum(lengths),
        "total_tasks": 1,
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": 30,
        "splits": {"train": "0:3"},
        "data_path": V3_DATA_PATH,
        "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4",
        "features": features,
    }
    (root / "meta").mkdir(parents=True)
    (root / "meta/info.json").write_text(json.dumps(info, indent=4))
    start = np.concatenate([[0], np.cumsum(lengths)])
    for file in (0, 1):
        picked = [e for e in range(3) if file_of[e] == file]
        columns = {
            "observation.state": pa.array(
                [list(r) for e in picked for r in data["state"][e]], pa.list_(pa.float32())
            ),
            "observation.speed": pa.array(np.concatenate([data["speed"][e] for e in picked])),
            "action": pa.array([list(r) for e in picked for r in data["action"][e]], pa.list_(pa.float32())),
            "timestamp": pa.array(
                np.concatenate([np.arange(lengths[e]) / 30 for e in picked]).astype(np.float32)
            ),
            "frame_index": pa.array(np.concatenate([np.arange(lengths[e]) for e in picked])),
            "episode_index": pa.array(np.concatenate([np.full(lengths[e], e) for e in picked])),
            "index": pa.array(np.concatenate([np.arange(start[e], start[e + 1]) for e in picked])),
            "task_index": pa.array(np.zeros(sum(lengths[e] for e in picked), dtype=np.int64)),
        }
        path = root / V3_DATA_PATH.format(chunk_index=0, file_index=file)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.table(columns), path)
    for meta_file, episodes in ((0, [0, 1]), (1, [2])):
        rows = {
            "episode_index": episodes,
            "tasks": [["fold the towel"]] * len(episodes),
            "length": [lengths[e] for e in episodes],
            "data/chunk_index": [0] * len(episodes),
            "data/file_index": [file_of[e] for e in episodes],
            "dataset_from_index": [int(start[e]) for e in episodes],
            "dataset_to_index": [int(start[e + 1]) for e in episodes],
            "videos/observation.images.front/chunk_index": [0] * len(episodes),
            "videos/observation.images.front/from_timestamp": [0.0] * len(episodes),
            "stats/action/mean": [data["action"][e].mean(0).tolist() for e in episodes],
            "meta/episodes/chunk_index": [0] * len(episodes),
            "meta/episodes/file_index": [meta_file] * len(episodes),
        }
        path = root / V3_EPISODES_PATH.format(chunk_index=0, file_index=meta_file)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.table(rows), path)
    pd.DataFrame({"task_index": [0]}, index=pd.Index(["fold the towel"], name="task")).to_parquet(
        root / "meta/tasks.parquet"
    )
    return data


def test_lerobot_reader_takes_a_dataset_written_the_way_lerobot_writes(tmp_path: Path) -> None:
    data = _lerobot_like(tmp_path / "towels")
    episodes = read_lerobot(tmp_path / "towels", state=["observation.state", "observation.speed"])
    assert episodes.ids == ("0", "1", "2") and episodes.fps == 30.0
    assert episodes.action_names == tuple(f"j{i}" for i in range(6))
    for e in range(3):
        expected = np.concatenate([data["state"][e], data["speed"][e][:, None]], axis=1)
        np.testing.assert_array_equal(episodes.states[e], expected.astype(np.float64))
        np.testing.assert_array_equal(episodes.actions[e], data["action"][e].astype(np.float64))


def test_lerobot_reader_rejects_a_video_as_state(tmp_path: Path) -> None:
    _lerobot_like(tmp_path / "towels")
    with pytest.raises(DatasetError, match=r"info\.json.*observation\.images\.front.*not a numeric vector"):
        read_lerobot(tmp_path / "towels", state="observation.images.front")


# ---------------------------------------------------------------- robomimic layout


def test_robomimic_file_follows_the_documented_structure(
    exported: dict[str, Path], subtle_pool: Dataset
) -> None:
    demos = sorted(subtle_pool.demos, key=lambda d: d.demo_id)
    with h5py.File(exported["robomimic"], "r") as f:
        data = f["data"]
        assert int(data.attrs["total"]) == sum(d.length for d in demos)
        env_args = json.loads(data.attrs["env_args"])
        assert {"env_name", "type", "env_kwargs"} <= set(env_args)
        assert env_args["env_kwargs"]["control_freq"] == 20.0
        assert sorted(data, key=lambda k: int(k.split("_")[1])) == [f"demo_{i}" for i in range(len(demos))]
        for i, demo in enumerate(demos):
            group = data[f"demo_{i}"]
            n = int(group.attrs["num_samples"])
            assert n == demo.length
            assert group["actions"].shape == (n, ACTION_DIM)
            assert group["rewards"].shape == (n,) and group["dones"].shape == (n,)
            assert group["dones"][-1] == 1 and group["dones"][:-1].sum() == 0
            assert group["states"].shape == (n, STATE_DIM)
            assert set(group["obs"]) == set(group["next_obs"])
            for key in group["obs"]:
                assert group["obs"][key].shape[0] == n
            np.testing.assert_array_equal(
                np.concatenate([group["obs"][k][()] for k in sorted(group["obs"])], axis=1), demo.states
            )
        for key in f["mask"]:
            assert f["mask"][key].dtype.kind == "S", "filter keys are arrays of demo names as bytes"


def test_robomimic_label_filter_keys_partition_the_pool(
    exported: dict[str, Path], subtle_pool: Dataset
) -> None:
    masks = filter_keys(exported["robomimic"])
    labels = label_table(subtle_pool)
    assert masks == label_masks(labels)
    assert sorted(masks[CLEAN] + masks["defective"]) == sorted(f"demo_{i}" for i in range(200))
    by_defect = [d for k, v in masks.items() if k not in (CLEAN, "defective") for d in v]
    assert sorted(by_defect) == sorted(masks["defective"])
    for demo in masks["tremor"]:
        assert subtle_pool.labels[labels.loc[int(demo[5:]), "study_id"]].defect == "tremor"


def test_robomimic_round_trip_is_exact(exported: dict[str, Path], subtle_pool: Dataset) -> None:
    episodes = read_robomimic(exported["robomimic"])
    assert episodes.state_features == ("obs/ee_pos", "obs/ee_rot", "obs/gripper", "obs/object_pos")
    demos = sorted(subtle_pool.demos, key=lambda d: d.demo_id)
    for demo, states, actions in zip(demos, episodes.states, episodes.actions, strict=True):
        np.testing.assert_array_equal(states, demo.states)
        np.testing.assert_array_equal(actions, demo.actions)


def _robomimic_like(path: Path) -> dict[str, dict[str, np.ndarray]]:
    """A file laid out like robomimic's v0.1 multi-human low-dim datasets, without our writer: robosuite
    obs keys, an image key, float32 actions, demos whose names do not sort as text, better/okay/worse."""
    rng = np.random.default_rng(1)
    demos = {}
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        for name, n in (("demo_0", 6), ("demo_2", 4), ("demo_10", 5), ("demo_1", 3)):
            group = data.create_group(name)
            obs = {
                "robot0_eef_pos": rng.normal(size=(n, 3)),
                "robot0_eef_quat": rng.normal(size=(n, 4)),
                "robot0_gripper_qpos": rng.normal(size=(n, 2)),
                "object": rng.normal(size=(n, 10)),
            }
            for key, value in obs.items():
                group.create_dataset(f"obs/{key}", data=value)
            group.create_dataset("obs/agentview_image", data=np.zeros((n, 8, 8, 3), np.uint8))
            actions = rng.uniform(-1, 1, size=(n, 7)).astype(np.float32)
            group.create_dataset("actions", data=actions)
            group.create_dataset("rewards", data=np.zeros(n))
            group.create_dataset("dones", data=np.eye(n)[-1])
            group.create_dataset("states", data=rng.normal(size=(n, 32)))
            group.attrs["num_samples"] = n
            demos[name] = {**obs, "actions": actions}
        data.attrs["total"] = 18
        data.attrs["env_args"] = json.dumps(
            {"env_name": "PickPlaceCan", "type": 1, "env_kwargs": {"control_freq": 20}}
        )
        for key, names in (("better", ["demo_0", "demo_10"]), ("okay", ["demo_2"]), ("worse", ["demo_1"])):
            f.create_dataset(f"mask/{key}", data=np.array(names, dtype="S"))
        f.create_dataset("mask/train", data=np.array(["demo_0", "demo_1", "demo_2"], dtype="S"))
    return demos


def test_robomimic_reader_takes_a_robosuite_style_file(tmp_path: Path) -> None:
    demos = _robomimic_like(tmp_path / "can_mh.hdf5")
    episodes = read_episodes("robomimic", tmp_path / "can_mh.hdf5")
    assert episodes.ids == ("demo_0", "demo_1", "demo_2", "demo_10"), "demos in robomimic's numeric order"
    assert episodes.indices == (0, 1, 2, 10) and episodes.fps == 20.0
    keys = ("object", "robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos")
    assert episodes.state_features == tuple(f"obs/{k}" for k in keys), "low-dim obs only, sorted"
    for name, states, actions in zip(episodes.ids, episodes.states, episodes.actions, strict=True):
        np.testing.assert_array_equal(states, np.concatenate([demos[name][k] for k in keys], axis=1))
        np.testing.assert_array_equal(actions, demos[name]["actions"].astype(np.float64))
    chosen = read_robomimic(tmp_path / "can_mh.hdf5", state=["obs/robot0_eef_pos", "obs/robot0_gripper_qpos"])
    assert chosen.states[0].shape == (6, 5)
    assert filter_keys(tmp_path / "can_mh.hdf5")["better"] == ["demo_0", "demo_10"]


# ---------------------------------------------------------------- bad input


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory, subtle_pool: Dataset) -> dict[str, Path]:
    """Twelve demos, four per LeRobot data file, to copy and corrupt."""
    pool = Dataset(
        subtle_pool.demos[:12],
        type(subtle_pool.labels)({d.demo_id: subtle_pool.labels[d.demo_id] for d in subtle_pool.demos[:12]}),
    )
    out = tmp_path_factory.mktemp("small")
    return export_pool(
        pool,
        out,
        "small",
        NumpyTestbed(SimConfig()),
        ("lerobot", "robomimic"),
        FileLayout(episodes_per_file=4),
    )


def _rewrite_parquet(path: Path, edit) -> None:
    frame = edit(pq.read_table(path).to_pandas())
    # from_pandas=False: a NaN stays a NaN (pandas semantics would turn it into a null)
    pq.write_table(pa.table({c: pa.array(list(frame[c]), from_pandas=False) for c in frame.columns}), path)


def _lerobot_nan(root: Path) -> None:
    def edit(frame: pd.DataFrame) -> pd.DataFrame:
        row = frame.index[(frame["episode_index"] == 2) & (frame["frame_index"] == 7)][0]
        state = np.array(frame.at[row, "observation.state"], dtype=np.float64)
        state[1] = np.nan
        frame.at[row, "observation.state"] = state
        return frame

    _rewrite_parquet(root / "data/chunk-000/file-000.parquet", edit)


def _lerobot_null_actions(root: Path) -> None:
    def edit(frame: pd.DataFrame) -> pd.DataFrame:
        last = frame.index[frame["episode_index"] == 9][-2:]
        frame["action"] = [
            None if i in last else a for i, a in zip(frame.index, frame["action"], strict=True)
        ]
        return frame

    _rewrite_parquet(root / "data/chunk-000/file-002.parquet", edit)


def _lerobot_empty(root: Path) -> None:
    _rewrite_parquet(root / "data/chunk-000/file-001.parquet", lambda f: f[f["episode_index"] != 5])
    _rewrite_parquet(
        root / "meta/episodes/chunk-000/file-001.parquet",
        lambda f: f.assign(length=np.where(f["episode_index"] == 5, 0, f["length"])),
    )


def _lerobot_version(root: Path) -> None:
    info = json.loads((root / "meta/info.json").read_text())
    (root / "meta/info.json").write_text(json.dumps({**info, "codebase_version": "v2.1"}))


def _info(root: Path, **changes: object) -> None:
    info = json.loads((root / "meta/info.json").read_text())
    for key, value in changes.items():
        if "." in key:
            group, name = key.split(".")
            info[group][name] = value
        else:
            info[key] = value
    (root / "meta/info.json").write_text(json.dumps(info))


def _list_of(kind: pa.DataType):
    """Rewrite the action column of the first data file as lists of `kind` (strings, bools)."""

    def corrupt(root: Path) -> None:
        path = root / "data/chunk-000/file-000.parquet"
        table = pq.read_table(path)
        values = [
            [str(v) if kind == pa.string() else v > 0 for v in row] for row in table["action"].to_pylist()
        ]
        index = table.schema.get_field_index("action")
        pq.write_table(table.set_column(index, "action", pa.array(values, pa.list_(kind))), path)

    return corrupt


def _duplicate_frame(root: Path) -> None:
    def edit(frame: pd.DataFrame) -> pd.DataFrame:
        row = frame.index[(frame["episode_index"] == 1) & (frame["frame_index"] == 1)][0]
        frame.at[row, "frame_index"] = 0  # frame 0 twice, frame 1 missing: the count still agrees
        return frame

    _rewrite_parquet(root / "data/chunk-000/file-000.parquet", edit)


def _unlisted_episode(root: Path) -> None:
    _rewrite_parquet(root / "meta/episodes/chunk-000/file-000.parquet", lambda f: f[f["episode_index"] != 3])


def _float_episode_index(root: Path) -> None:
    _rewrite_parquet(
        root / "data/chunk-000/file-000.parquet", lambda f: f.assign(episode_index=f["episode_index"] + 0.5)
    )


def _truncate(root: Path) -> None:
    path = root / "data/chunk-000/file-001.parquet"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


LEROBOT_BAD = {  # case: (corrupt, overrides, what the message must name: file, episode, problem, fix)
    "missing file": (
        lambda r: (r / "data/chunk-000/file-001.parquet").unlink(),
        {},
        ("data/chunk-000/file-001.parquet", "episode 4", "missing file", "copy the whole dataset"),
    ),
    "missing column": (
        lambda r: _rewrite_parquet(r / "data/chunk-000/file-000.parquet", lambda f: f.drop(columns="action")),
        {},
        ("data/chunk-000/file-000.parquet", "episode 0", "missing column(s) action", "select features"),
    ),
    "unknown feature": (
        lambda r: None,
        {"state": "observation.joints"},
        ("meta/info.json", "", "no feature 'observation.joints'", "dataset.state="),
    ),
    "empty episode": (
        _lerobot_empty,
        {},
        ("small_lerobot", "episode 5", "length 0", "drop the empty episode"),
    ),
    "nan": (_lerobot_nan, {}, ("small_lerobot", "episode 2", "nan at step 7, column 1", "repair or drop")),
    "mismatched lengths": (
        _lerobot_null_actions,
        {},
        ("data/chunk-000/file-002.parquet", "episode 9", "action is null at frame", "fill those frames"),
    ),
    "unsupported version": (
        _lerobot_version,
        {},
        ("meta/info.json", "", "unsupported codebase_version 'v2.1'", "convert_dataset_v21_to_v30"),
    ),
    # found on damaged files: each was a traceback, a silent acceptance or a misleading message
    "list of strings": (
        _list_of(pa.string()),
        {},
        ("file-000.parquet", "", "action is a list of string, not of numbers", "rewrite the column"),
    ),
    "list of bools": (
        _list_of(pa.bool_()),
        {},
        ("file-000.parquet", "", "action is a list of bool", "select numeric vector features"),
    ),
    "duplicated frame": (
        _duplicate_frame,
        {},
        ("file-000.parquet", "episode 1", "frame_index 0 appears twice", "repair the frame_index"),
    ),
    "unlisted episode": (
        _unlisted_episode,
        {},
        ("file-000.parquet", "", "frames of episode(s) 3 that meta/episodes does not place", "re-create"),
    ),
    "float episode_index": (
        _float_episode_index,
        {},
        ("file-000.parquet", "", "column episode_index is double, not integers", "restore the file"),
    ),
    "truncated parquet": (
        _truncate,
        {},
        ("data/chunk-000/file-001.parquet", "", "not a readable parquet file", "restore the file"),
    ),
    "info.json a list": (
        lambda r: (r / "meta/info.json").write_text("[]"),
        {},
        ("meta/info.json", "", "holds a JSON list, not an object", "restore meta/info.json"),
    ),
    "feature a string": (
        lambda r: _info(r, **{"features.action": "float32"}),
        {},
        ("meta/info.json", "", "features.action is 'float32', not an object", "restore meta/info.json"),
    ),
    "bad data_path": (
        lambda r: _info(r, data_path="data/{foo}.parquet"),
        {},
        ("meta/info.json", "", "data_path 'data/{foo}.parquet' has a placeholder", "lerobot's template"),
    ),
    "fps zero": (
        lambda r: _info(r, fps=0),
        {},
        ("meta/info.json", "", "fps is 0, not a positive", "dataset.fps="),
    ),
    "fps negative": (lambda r: _info(r, fps=-10), {}, ("meta/info.json", "", "fps is -10", "fix fps in")),
    "fps text": (lambda r: _info(r, fps="fast"), {}, ("meta/info.json", "", "fps is 'fast'", "dataset.fps=")),
    "version a number": (
        lambda r: _info(r, codebase_version=3.0),
        {},
        (
            "meta/info.json",
            "",
            "codebase_version is the float 3.0, not a string",
            '"codebase_version": "v3.0"',
        ),
    ),
}


def _h5(path: Path, edit) -> None:
    with h5py.File(path, "a") as f:
        edit(f)


def _robomimic_empty(f: h5py.File) -> None:
    demo = f["data/demo_2"]
    for name in ["actions", *(f"obs/{k}" for k in demo["obs"])]:
        width = demo[name].shape[1:]
        del demo[name]
        demo.create_dataset(name, data=np.zeros((0, *width)))
    demo.attrs["num_samples"] = 0


def _robomimic_nan(f: h5py.File) -> None:
    f["data/demo_1/obs/ee_pos"][3, 1] = np.nan


def _robomimic_short_actions(f: h5py.File) -> None:
    actions = f["data/demo_4/actions"][()]
    del f["data/demo_4/actions"]
    f["data/demo_4"].create_dataset("actions", data=actions[:-1])


def _delete_demo_listed_in_a_mask(f: h5py.File) -> None:
    f.create_dataset("mask/train", data=np.array([f"demo_{i}" for i in range(12)], dtype="S"))
    del f["data/demo_3"]


def _demo_as_dataset(f: h5py.File) -> None:
    del f["data/demo_7"]
    f.create_dataset("data/demo_7", data=np.zeros((5, 3)))


def _control_freq(value: object):
    def edit(f: h5py.File) -> None:
        env_args = json.loads(f["data"].attrs["env_args"])
        env_args["env_kwargs"]["control_freq"] = value
        f["data"].attrs["env_args"] = json.dumps(env_args)

    return edit


FOLDER = "folder"  # a folder named like an .hdf5 file, in place of one

ROBOMIMIC_BAD = {
    "missing file": (
        None,
        {},
        ("nowhere.hdf5", "", "missing file", "point dataset.path at a robomimic .hdf5 file"),
    ),
    "folder named .hdf5": (
        FOLDER,
        {},
        ("small_robomimic.hdf5", "", "a folder, not a file", "robomimic .hdf5 file inside it"),
    ),
    "mask names a deleted demo": (
        _delete_demo_listed_in_a_mask,
        {},
        (
            "small_robomimic.hdf5",
            "",
            "1 demo(s) the file does not have: demo_3 (in mask/",
            "remove them",
        ),
    ),
    "demo is a dataset": (
        _demo_as_dataset,
        {},
        (
            "small_robomimic.hdf5",
            "episode demo_7",
            "data/demo_7 is a dataset, not a group",
            "repair or delete",
        ),
    ),
    "control_freq zero": (
        _control_freq(0),
        {},
        ("small_robomimic.hdf5", "", "gives control_freq 0, not a positive number", "dataset.fps="),
    ),
    "missing column": (
        lambda f: f["data/demo_3"].pop("actions"),
        {},
        ("small_robomimic.hdf5", "episode demo_3", "no dataset 'actions'", "select datasets that exist"),
    ),
    "unknown feature": (
        lambda f: None,
        {"state": ["obs/joint_pos"]},
        ("small_robomimic.hdf5", "episode demo_0", "no dataset 'obs/joint_pos'", "dataset.state=["),
    ),
    "empty episode": (
        _robomimic_empty,
        {},
        ("small_robomimic.hdf5", "episode demo_2", "length 0", "drop the empty episode"),
    ),
    "nan": (
        _robomimic_nan,
        {},
        ("small_robomimic.hdf5", "episode demo_1", "at step 3, column 1", "repair or drop"),
    ),
    "mismatched lengths": (
        _robomimic_short_actions,
        {},
        ("small_robomimic.hdf5", "episode demo_4", "steps but actions has", "every step needs both"),
    ),
}


def corrupted(fmt: str, case: str, small: dict[str, Path], where: Path) -> tuple[Path, dict, tuple]:
    """A corrupted copy of the small dataset in `fmt`: (path, reader overrides, expected message parts)."""
    import shutil

    if fmt == "lerobot":
        edit, overrides, expect = LEROBOT_BAD[case]
        path = where / "small_lerobot"
        shutil.copytree(small["lerobot"], path)
        edit(path)
        return path, overrides, expect
    edit, overrides, expect = ROBOMIMIC_BAD[case]
    if edit is None:
        return where / "nowhere.hdf5", overrides, expect
    path = where / "small_robomimic.hdf5"
    if edit == FOLDER:
        path.mkdir()
        return path, overrides, expect
    shutil.copyfile(small["robomimic"], path)
    _h5(path, edit)
    return path, overrides, expect


BAD_CASES = [("lerobot", c) for c in LEROBOT_BAD] + [("robomimic", c) for c in ROBOMIMIC_BAD]


@pytest.mark.parametrize(("fmt", "case"), BAD_CASES)
def test_bad_input_names_the_file_the_episode_and_the_fix(
    tmp_path: Path, small: dict[str, Path], fmt: str, case: str
) -> None:
    path, overrides, (file, episode, problem, fix) = corrupted(fmt, case, small, tmp_path)
    with pytest.raises(DatasetError) as raised:
        read_episodes(fmt, path, **overrides)
    message = str(raised.value)
    for part in (file, episode, problem, fix):
        assert part in message, f"{part!r} missing from: {message}"


def test_a_clean_copy_reads(small: dict[str, Path]) -> None:
    for fmt in ("lerobot", "robomimic"):
        assert len(read_episodes(fmt, small[fmt])) == 12


def test_a_given_frame_rate_replaces_a_damaged_one(tmp_path: Path, small: dict[str, Path]) -> None:
    """dataset.fps is the fix the rate errors name: with it, the file's own rate is not read."""
    path, _, _ = corrupted("robomimic", "control_freq zero", small, tmp_path)
    assert read_episodes("robomimic", path, fps=20.0).fps == 20.0
    root, _, _ = corrupted("lerobot", "fps text", small, tmp_path)
    assert read_episodes("lerobot", root, fps=15.0).fps == 15.0


def test_the_converter_hint_names_the_module_of_each_lerobot_version() -> None:
    """Checked against lerobot's tags: the module moved in 0.5.1; --root is the dataset folder from 0.5.0."""
    from study.data.formats.lerobot import CONVERT_FIX

    new, old = "lerobot.scripts.convert_dataset_v21_to_v30", "lerobot.datasets.v30.convert_dataset_v21_to_v30"
    assert CONVERT_FIX.index(">= 0.5.1") < CONVERT_FIX.index(new) < CONVERT_FIX.index("0.4.0-0.5.0")
    assert CONVERT_FIX.index("0.4.0-0.5.0") < CONVERT_FIX.index(old) and "--root=" in CONVERT_FIX


def test_a_vector_of_the_wrong_width_and_a_text_dataset_are_rejected(
    tmp_path: Path, small: dict[str, Path]
) -> None:
    import shutil

    root = tmp_path / "small_lerobot"
    shutil.copytree(small["lerobot"], root)

    def short_state(frame: pd.DataFrame) -> pd.DataFrame:
        row = frame.index[frame["episode_index"] == 1][3]
        frame.at[row, "observation.state"] = np.asarray(frame.at[row, "observation.state"])[:-1]
        return frame

    _rewrite_parquet(root / "data/chunk-000/file-000.parquet", short_state)
    with pytest.raises(
        DatasetError, match=r"file-000\.parquet, episode 1: observation\.state has 9 values at frame 3"
    ):
        read_lerobot(root)
    path = tmp_path / "text.hdf5"
    shutil.copyfile(small["robomimic"], path)
    _h5(path, lambda f: f.create_dataset("data/demo_0/obs/note", data=np.array([b"x"] * 3)))
    with pytest.raises(DatasetError, match=r"episode demo_0: dataset 'obs/note' is not numeric"):
        read_robomimic(path, state=["obs/note"])
