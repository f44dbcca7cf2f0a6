"""LeRobot v3.0 datasets read with pyarrow and pandas (no `lerobot` package); `lerobot_write.py` writes them.

The layout (LeRobotDataset v3.0, as lerobot's `datasets/utils.py` and
`dataset_metadata.py` define it):

    meta/info.json                            codebase_version "v3.0", fps, features (dtype, shape, names),
                                              data_path template, chunks_size, total_episodes/frames/tasks
    meta/stats.json                           per feature: min, max, mean, std, count
    meta/tasks.parquet                        index `task` (the instruction), column `task_index`
    meta/episodes/chunk-XXX/file-XXX.parquet  one row per episode: episode_index, tasks, length,
                                              data/chunk_index, data/file_index, dataset_from_index,
                                              dataset_to_index, meta/episodes/chunk_index, .../file_index,
                                              stats/<feature>/<stat>
    data/chunk-XXX/file-XXX.parquet           one row per frame, several episodes per file and several
                                              files per chunk: the feature columns plus timestamp,
                                              frame_index, episode_index, index, task_index

A feature of shape (k,) is a list column of k values (a fixed-size list when
written by `datasets`); a feature of shape (1,) is a plain scalar column.
The reader finds each episode through meta/episodes, never through file names.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from study.data.formats.episodes import (
    Episodes,
    as_columns,
    check_episode,
    dataset_error,
    feature_list,
    is_hdf5,
)

CODEBASE_VERSION = "v3.0"
INFO, STATS, TASKS, EPISODES_DIR = "meta/info.json", "meta/stats.json", "meta/tasks.parquet", "meta/episodes"
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
EPISODES_PATH = f"{EPISODES_DIR}/{CHUNK_FILE}.parquet"
DATA_PATH = f"data/{CHUNK_FILE}.parquet"
DEFAULT_STATE, DEFAULT_ACTION = "observation.state", "action"
FRAME_FEATURES = {  # added to every frame by lerobot (DEFAULT_FEATURES)
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}
EPISODE_COLUMNS = (
    "episode_index",
    "length",
    "data/chunk_index",
    "data/file_index",
    "dataset_from_index",
    "dataset_to_index",
)
NOT_NUMERIC = ("image", "video", "string")
# The converter moved between lerobot releases (checked against lerobot's tags v0.4.0 to v0.6.1), and
# --root is the dataset folder itself from 0.5.0 on (0.4.x reads <root>/<repo-id>).
CONVERT_FIX = (
    "convert it to v3.0 with lerobot's converter: lerobot >= 0.5.1 "
    "`python -m lerobot.scripts.convert_dataset_v21_to_v30 --repo-id=local/<name> --root=<this folder> "
    "--push-to-hub=false`; lerobot 0.4.0-0.5.0 `python -m lerobot.datasets.v30.convert_dataset_v21_to_v30` "
    "with the same flags (in 0.4.x --root is the folder above the dataset and --repo-id its name)"
)
READ_FIX = "restore the file from the dataset (download or copy it again)"


# ---------------------------------------------------------------- reading


def read_lerobot(
    root: Path | str,
    state: str | Sequence[str] | None = None,
    action: str | Sequence[str] | None = None,
    fps: float | None = None,
) -> Episodes:
    """Every episode of the LeRobot v3.0 dataset at `root`, states and actions by feature name.

    `fps` given: meta/info.json's fps is not read.
    """
    root = Path(root)
    info = read_info(root)
    state_features = feature_list(state, [DEFAULT_STATE])
    action_features = feature_list(action, [DEFAULT_ACTION])
    widths = {name: _vector_width(root, info, name) for name in (*state_features, *action_features)}
    meta = _episode_table(root)
    parts: dict[int, dict[str, np.ndarray]] = {}
    for (chunk, file), rows in meta.groupby(["data/chunk_index", "data/file_index"], sort=True):
        path = root / str(info["data_path"]).format(chunk_index=int(chunk), file_index=int(file))
        parts.update(_read_data_file(path, rows, widths, int(rows["episode_index"].iloc[0])))
    states, actions = [], []
    what = (" + ".join(state_features), " + ".join(action_features))
    for index in meta["episode_index"]:
        part = parts[int(index)]
        s = np.concatenate([part[n] for n in state_features], axis=1)
        a = np.concatenate([part[n] for n in action_features], axis=1)
        check_episode(root, int(index), s, a, what)
        states.append(s)
        actions.append(a)
    indices = tuple(int(i) for i in meta["episode_index"])
    return Episodes(
        source=root,
        format="lerobot",
        ids=tuple(str(i) for i in indices),
        indices=indices,
        states=tuple(states),
        actions=tuple(actions),
        state_features=state_features,
        action_features=action_features,
        action_names=tuple(n for f in action_features for n in _column_names(info, f, widths[f])),
        fps=fps if fps is not None else _frame_rate(root, info),
        state_names=tuple(n for f in state_features for n in _column_names(info, f, widths[f])),
    )


def read_info(root: Path) -> dict[str, Any]:
    """meta/info.json, checked for the v3.0 layout."""
    if root.is_file() and is_hdf5(root):  # the common mix-up: a robomimic file given as a LeRobot folder
        raise dataset_error(root, "this is an HDF5 file", "use dataset.format=robomimic")
    path = root / INFO
    if not path.is_file():
        hint = " (a v2.x dataset has meta/episodes.jsonl instead)" if (root / "meta").is_dir() else ""
        raise dataset_error(
            path,
            f"missing file{hint}",
            "point dataset.path at the root folder of a LeRobot v3.0 dataset (it holds meta/ and data/)",
        )
    try:
        info = json.loads(path.read_text())
    except ValueError as err:
        raise dataset_error(path, f"not valid JSON ({err})", "restore the file from the dataset") from None
    if not isinstance(info, dict):
        raise dataset_error(
            path,
            f"holds a JSON {type(info).__name__}, not an object",
            "restore meta/info.json from the dataset",
        )
    version = info.get("codebase_version", "<missing>")
    if not isinstance(version, str):
        raise dataset_error(
            path,
            f'codebase_version is the {type(version).__name__} {version!r}, not a string such as "v3.0"',
            'write it as a string: "codebase_version": "v3.0" (if the data is v3.0)',
        )
    if not version.startswith("v3."):
        raise dataset_error(
            path, f"unsupported codebase_version {version!r} (this reader needs v3.x)", CONVERT_FIX
        )
    for key, kind in (("features", dict), ("data_path", str)):
        if not isinstance(info.get(key), kind):
            problem = f"no {key!r} entry" if key not in info else f"{key!r} is not a JSON {kind.__name__}"
            raise dataset_error(path, problem, "restore meta/info.json from the dataset")
    try:
        str(info["data_path"]).format(chunk_index=0, file_index=0)
    except (KeyError, IndexError, ValueError) as err:
        raise dataset_error(
            path,
            f"data_path {info['data_path']!r} has a placeholder other than chunk_index and "
            f"file_index ({err!r})",
            f"restore it to lerobot's template {DATA_PATH!r}",
        ) from None
    return info


def _frame_rate(root: Path, info: dict[str, Any]) -> float | None:
    """meta/info.json's fps: None if absent, else a positive number."""
    if info.get("fps") is None:
        return None
    value = info["fps"]
    rate = float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else float("nan")
    if not np.isfinite(rate) or rate <= 0:
        raise dataset_error(
            root / INFO,
            f"fps is {value!r}, not a positive number of frames per second",
            "fix fps in meta/info.json, or give the rate with dataset.fps=<frames per second>",
        )
    return rate


def _vector_width(root: Path, info: dict[str, Any], name: str) -> int:
    """Columns of a numeric 1-D feature; a clear error for a missing or non-numeric one."""
    features = info["features"]
    numeric = sorted(
        k for k, v in features.items() if isinstance(v, dict) and v.get("dtype") not in NOT_NUMERIC
    )
    if name in features and not isinstance(features[name], dict):
        raise dataset_error(
            root / INFO,
            f"features.{name} is {features[name]!r}, not an object with dtype, shape and names",
            "restore meta/info.json from the dataset",
        )
    if name not in features:
        raise dataset_error(
            root / INFO,
            f"no feature {name!r} (numeric features: {', '.join(numeric)})",
            "select features that exist with dataset.state=... and dataset.action=...",
        )
    spec = features[name]
    shape = list(spec.get("shape") or [1])
    if spec.get("dtype") in NOT_NUMERIC or len(shape) != 1:
        raise dataset_error(
            root / INFO,
            f"feature {name!r} is {spec.get('dtype')} of shape {shape}, not a numeric vector",
            f"select numeric vector features (one of {', '.join(numeric)})",
        )
    return int(shape[0])


def _episode_table(root: Path) -> pd.DataFrame:
    """All rows of meta/episodes/*/*.parquet (the episode-boundary columns), sorted by episode_index."""
    files = sorted((root / EPISODES_DIR).glob("chunk-*/file-*.parquet"))
    if not files:
        raise dataset_error(
            root / EPISODES_PATH.format(chunk_index=0, file_index=0),
            "missing file: the dataset has no episode metadata",
            "copy the whole dataset, including meta/episodes/",
        )
    tables = []
    for path in files:
        missing = [c for c in EPISODE_COLUMNS if c not in _schema(path).names]
        if missing:
            raise dataset_error(
                path, f"missing column(s) {', '.join(missing)}", "rewrite the episode metadata with lerobot"
            )
        table = _table(path, list(EPISODE_COLUMNS))
        _require_integers(path, table, EPISODE_COLUMNS)
        tables.append(table.to_pandas())
    meta = pd.concat(tables, ignore_index=True).sort_values("episode_index", kind="stable")
    duplicated = meta["episode_index"].duplicated()
    if duplicated.any():
        raise dataset_error(
            root / EPISODES_DIR,
            "episode listed twice in the episode metadata",
            "remove the duplicate row",
            int(meta.loc[duplicated, "episode_index"].iloc[0]),
        )
    return meta.reset_index(drop=True)


def _read_data_file(
    path: Path, rows: pd.DataFrame, widths: dict[str, int], first_episode: int
) -> dict[int, dict[str, np.ndarray]]:
    """The frames of the episodes in `rows`, from one data file, per episode and feature, in frame order."""
    if not path.is_file():
        raise dataset_error(
            path, "missing file (the episode metadata points here)", "copy the whole dataset", first_episode
        )
    columns = ["episode_index", "frame_index", *widths]
    missing = [c for c in columns if c not in _schema(path).names]
    if missing:
        raise dataset_error(
            path,
            f"missing column(s) {', '.join(missing)}",
            "select features stored in the data files (dataset.state, dataset.action)",
            first_episode,
        )
    table = _table(path, columns)
    _require_integers(path, table, ("episode_index", "frame_index"))
    episode = table["episode_index"].to_numpy()
    frame = table["frame_index"].to_numpy()
    _require_listed(path, episode, rows)
    order = np.lexsort((frame, episode))
    matrices = {n: _matrix(path, table[n], w, n, episode, frame)[order] for n, w in widths.items()}
    episode, frame = episode[order], frame[order]
    out = {}
    for index, length in zip(rows["episode_index"], rows["length"], strict=True):
        start, stop = np.searchsorted(episode, [index, index + 1])
        if stop - start != length:
            raise dataset_error(
                path,
                f"the episode metadata gives length {length} but this file holds {stop - start} frames",
                "the metadata and the data disagree: re-create the dataset's meta/episodes with lerobot",
                int(index),
            )
        _require_frame_order(path, frame[start:stop], int(index))
        out[int(index)] = {n: m[start:stop] for n, m in matrices.items()}
    return out


def _schema(path: Path) -> pa.Schema:
    try:
        return pq.read_schema(path)
    except (pa.ArrowException, OSError) as err:
        raise dataset_error(path, f"not a readable parquet file ({err})", READ_FIX) from None


def _table(path: Path, columns: list[str]) -> pa.Table:
    try:
        return pq.read_table(path, columns=columns)
    except (pa.ArrowException, OSError) as err:
        raise dataset_error(path, f"not a readable parquet file ({err})", READ_FIX) from None


def _require_integers(path: Path, table: pa.Table, columns: Sequence[str]) -> None:
    """Index columns are integers: a float or text episode_index would pair frames with the wrong episode."""
    for name in columns:
        kind = table.schema.field(name).type
        if not pa.types.is_integer(kind):
            raise dataset_error(
                path, f"column {name} is {kind}, not integers (lerobot writes int64)", READ_FIX
            )


def _require_listed(path: Path, episode: np.ndarray, rows: pd.DataFrame) -> None:
    """Every frame of this file belongs to an episode whose meta/episodes row points at this file."""
    stray = np.setdiff1d(np.unique(episode), rows["episode_index"].to_numpy())
    if len(stray):
        raise dataset_error(
            path,
            f"holds {int(np.isin(episode, stray).sum())} frames of episode(s) "
            f"{', '.join(str(int(e)) for e in stray[:5])} that meta/episodes does not place in this file",
            "the metadata and the data disagree: re-create the dataset's meta/episodes with lerobot",
        )


def _require_frame_order(path: Path, frame: np.ndarray, episode: int) -> None:
    """frame_index of one episode (sorted) runs 0, 1, ..., T-1: each frame once."""
    wrong = np.flatnonzero(frame != np.arange(len(frame)))
    if len(wrong):
        at = int(wrong[0])
        twice = at + 1 < len(frame) and frame[at] == frame[at + 1] or at > 0 and frame[at] == frame[at - 1]
        problem = f"frame_index {int(frame[at])} appears twice" if twice else f"frame_index {at} is missing"
        raise dataset_error(
            path,
            f"{problem} (an episode's frames are numbered 0..{len(frame) - 1} once each)",
            "repair the frame_index column or drop the episode",
            episode,
        )


def _matrix(
    path: Path, column: pa.ChunkedArray, width: int, name: str, episode: np.ndarray, frame: np.ndarray
) -> np.ndarray:
    """(rows, width) float64 of a scalar or list column; nulls and wrong widths are errors."""
    array = column.combine_chunks()
    if array.null_count:
        row = int(np.flatnonzero(array.is_null().to_numpy(zero_copy_only=False))[0])
        raise dataset_error(
            path,
            f"{name} is null at frame {int(frame[row])} ({array.null_count} null frames in this file), "
            "so the episode has fewer values of it than frames",
            "fill those frames or drop them (or the episode)",
            int(episode[row]),
        )
    kind = array.type
    if pa.types.is_fixed_size_list(kind) or pa.types.is_list(kind) or pa.types.is_large_list(kind):
        sizes = pc.list_value_length(array).to_numpy(zero_copy_only=False)
        values = pc.list_flatten(array)
        if not (pa.types.is_integer(values.type) or pa.types.is_floating(values.type)):
            raise dataset_error(
                path,
                f"{name} is a list of {values.type}, not of numbers (meta/info.json declares "
                "a numeric vector)",
                "select numeric vector features, or rewrite the column as float32",
            )
        bad = np.flatnonzero(sizes != width)
        if len(bad):
            row = int(bad[0])
            raise dataset_error(
                path,
                f"{name} has {int(sizes[row])} values at frame {int(frame[row])}, not the {width} "
                "meta/info.json declares",
                "make every frame of the feature the shape meta/info.json declares",
                int(episode[row]),
            )
        if values.null_count:  # a null inside a vector: report the frame it sits in
            first = int(np.flatnonzero(values.is_null().to_numpy(zero_copy_only=False))[0])
            row = int(pc.list_parent_indices(array).to_numpy()[first])
            raise dataset_error(
                path,
                f"{name} holds a null value at frame {int(frame[row])}",
                "fill the missing values or drop the episode",
                int(episode[row]),
            )
        return values.to_numpy(zero_copy_only=False).astype(np.float64).reshape(-1, width)
    if width != 1 or not (pa.types.is_integer(kind) or pa.types.is_floating(kind)):
        raise dataset_error(
            path, f"{name} is a {kind} column, not a vector of {width}", "select numeric vector features"
        )
    return as_columns(array.to_numpy(zero_copy_only=False).astype(np.float64))


def _column_names(info: dict[str, Any], feature: str, width: int) -> list[str]:
    """Per-column names from meta/info.json (a list, or a dict of lists), else `feature[i]`."""
    names = info["features"][feature].get("names")
    if isinstance(names, dict):
        names = [n for group in names.values() for n in (group if isinstance(group, list) else [group])]
    if isinstance(names, list) and len(names) == width:
        return [str(n) for n in names]
    return [f"{feature}[{i}]" for i in range(width)]
