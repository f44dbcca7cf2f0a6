"""LeRobot v3.0 datasets written with pyarrow (no `lerobot` package): the layout `lerobot.py` reads."""

from __future__ import annotations

import json
import shlex
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from study.data.formats.episodes import Episodes
from study.data.formats.lerobot import (
    CODEBASE_VERSION,
    DATA_PATH,
    DEFAULT_ACTION,
    DEFAULT_STATE,
    EPISODES_PATH,
    FRAME_FEATURES,
    INFO,
    STATS,
    TASKS,
)


@dataclass(frozen=True)
class FileLayout:
    """How a written dataset is split: episodes per data file, files per chunk (lerobot's chunks_size)."""

    episodes_per_file: int = 100
    chunks_size: int = 1000

    def __post_init__(self) -> None:
        if self.episodes_per_file < 1 or self.chunks_size < 1:
            raise ValueError("episodes_per_file and chunks_size must be >= 1")

    def place(self, file_number: int) -> dict[str, int]:
        return {"chunk_index": file_number // self.chunks_size, "file_index": file_number % self.chunks_size}


def write_lerobot(
    root: Path,
    episodes: Episodes,
    *,
    state_names: Sequence[str],
    action_names: Sequence[str],
    fps: float,
    task: str,
    robot_type: str | None = None,
    layout: FileLayout = FileLayout(),
) -> None:
    """Write `episodes` as a LeRobot v3.0 dataset into `root`, a new or empty folder.

    States become `observation.state`, actions `action`, both float64 (a dtype
    lerobot accepts) so that values read back are exactly the ones written.
    Episode indices are renumbered 0..n-1 in the given order, as lerobot requires.
    """
    root.mkdir(parents=True, exist_ok=True)
    if any(root.iterdir()):
        raise ValueError(f"{root} is not empty: a LeRobot dataset is written into a new folder")
    features = {
        DEFAULT_STATE: _vector_feature(episodes.states, state_names),
        DEFAULT_ACTION: _vector_feature(episodes.actions, action_names),
        **{k: {"dtype": v, "shape": [1], "names": None} for k, v in FRAME_FEATURES.items()},
    }
    lengths = np.array([len(s) for s in episodes.states], dtype=np.int64)
    bounds = np.concatenate([[0], np.cumsum(lengths)])
    rows, episode_stats = [], []
    n_files = -(-len(episodes) // layout.episodes_per_file)
    for number in range(n_files):
        place = layout.place(number)
        chosen = range(
            number * layout.episodes_per_file, min(len(episodes), (number + 1) * layout.episodes_per_file)
        )
        frames = _frame_table(episodes, chosen, bounds, fps)
        path = root / DATA_PATH.format(**place)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(frames, path)
        for e in chosen:
            part = frames.slice(int(bounds[e] - bounds[chosen[0]]), int(lengths[e]))
            episode_stats.append(_stats(part, features))
            rows.append(_episode_row(e, task, lengths[e], bounds, place))
    _write_episode_metadata(root, rows, episode_stats, layout)
    pd.DataFrame({"task_index": [0]}, index=pd.Index([task], name="task")).to_parquet(root / TASKS)
    (root / STATS).write_text(json.dumps(_stats(_all_frames(root, n_files, layout), features), indent=4))
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": robot_type,
        "total_episodes": len(episodes),
        "total_frames": int(bounds[-1]),
        "total_tasks": 1,
        "chunks_size": layout.chunks_size,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": int(fps) if float(fps).is_integer() else float(fps),
        "splits": {"train": f"0:{len(episodes)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": features,
    }
    (root / INFO).write_text(json.dumps(info, indent=4))


def _vector_feature(arrays: Sequence[np.ndarray], names: Sequence[str]) -> dict[str, Any]:
    width = arrays[0].shape[1]
    if len(names) != width:
        raise ValueError(f"{len(names)} column names for a feature of {width} columns")
    return {"dtype": "float64", "shape": [width], "names": list(names)}


def _vectors(arrays: list[np.ndarray]) -> pa.FixedSizeListArray:
    stacked = np.concatenate(arrays).astype(np.float64)
    return pa.FixedSizeListArray.from_arrays(pa.array(stacked.reshape(-1)), stacked.shape[1])


def _frame_table(episodes: Episodes, chosen: range, bounds: np.ndarray, fps: float) -> pa.Table:
    frame = np.concatenate([np.arange(len(episodes.states[e])) for e in chosen]).astype(np.int64)
    episode = np.concatenate([np.full(len(episodes.states[e]), e) for e in chosen]).astype(np.int64)
    return pa.table(
        {
            DEFAULT_STATE: _vectors([episodes.states[e] for e in chosen]),
            DEFAULT_ACTION: _vectors([episodes.actions[e] for e in chosen]),
            "timestamp": pa.array((frame / fps).astype(np.float32)),
            "frame_index": pa.array(frame),
            "episode_index": pa.array(episode),
            "index": pa.array(np.arange(bounds[chosen[0]], bounds[chosen[-1] + 1], dtype=np.int64)),
            "task_index": pa.array(np.zeros(len(frame), dtype=np.int64)),
        }
    )


def _stats(frames: pa.Table, features: dict[str, Any]) -> dict[str, dict[str, list]]:
    """min, max, mean, std (ddof 0) and count of each feature over the given frames."""
    out = {}
    for name, spec in features.items():
        column = frames[name].combine_chunks()
        if pa.types.is_fixed_size_list(column.type):
            values = column.flatten().to_numpy().reshape(-1, spec["shape"][0])
        else:
            values = column.to_numpy().astype(np.float64)[:, None]
        out[name] = {
            "min": values.min(axis=0).tolist(),
            "max": values.max(axis=0).tolist(),
            "mean": values.mean(axis=0).tolist(),
            "std": values.std(axis=0).tolist(),
            "count": [len(values)],
        }
    return out


def _episode_row(e: int, task: str, length: int, bounds: np.ndarray, place: dict[str, int]) -> dict:
    return {
        "episode_index": e,
        "tasks": [task],
        "length": int(length),
        "data/chunk_index": place["chunk_index"],
        "data/file_index": place["file_index"],
        "dataset_from_index": int(bounds[e]),
        "dataset_to_index": int(bounds[e + 1]),
    }


def _write_episode_metadata(root: Path, rows: list[dict], stats: list[dict], layout: FileLayout) -> None:
    """meta/episodes/chunk-000/file-XXX.parquet, `episodes_per_file` rows per file, with flattened stats."""
    for number in range(-(-len(rows) // layout.episodes_per_file)):
        place = layout.place(number)
        part = slice(number * layout.episodes_per_file, (number + 1) * layout.episodes_per_file)
        columns: dict[str, list] = {}
        for row, episode_stats in zip(rows[part], stats[part], strict=True):
            row = {
                **row,
                "meta/episodes/chunk_index": place["chunk_index"],
                "meta/episodes/file_index": place["file_index"],
            }
            for feature, values in episode_stats.items():
                row.update({f"stats/{feature}/{stat}": v for stat, v in values.items()})
            for key, value in row.items():
                columns.setdefault(key, []).append(value)
        path = root / EPISODES_PATH.format(**place)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.table(columns), path)


def _all_frames(root: Path, n_files: int, layout: FileLayout) -> pa.Table:
    return pa.concat_tables(
        [pq.read_table(root / DATA_PATH.format(**layout.place(i))) for i in range(n_files)]
    )


def lerobot_command(root: Path, name: str, drop: Sequence[int]) -> str:
    """The `lerobot-edit-dataset` line that writes a copy of `root` without the episodes `drop`.

    For lerobot >= 0.5.0: `--root`/`--new_root` are the input and output folders
    themselves (0.4.x has no --new_root); the repo ids only name the datasets locally.
    """
    return " ".join(
        [
            "lerobot-edit-dataset",
            f"--repo_id local/{shlex.quote(name)}",
            f"--root {shlex.quote(str(root))}",
            f"--new_repo_id local/{shlex.quote(name)}_curated",
            f"--new_root {shlex.quote(str(root) + '_curated')}",
            "--operation.type delete_episodes",
            f'--operation.episode_indices "{json.dumps([int(i) for i in drop])}"',
        ]
    )
