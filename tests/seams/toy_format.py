"""A dataset format from outside the study: one `.npz` file, `states_<i>` and `actions_<i>` per episode.

All a format needs is this module; `dataset.format=tests.seams.toy_format:TOY` names it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from study.data.formats import DatasetFormat, Episodes, dataset_error, register_format


def read_toy(
    path: Path, state: str | Sequence[str] | None, action: str | Sequence[str] | None, fps: float | None
):
    if not path.is_file():
        raise dataset_error(path, "no such .npz file", "give dataset.path the file written by write_toy")
    with np.load(path) as arrays:
        n = len([k for k in arrays.files if k.startswith("states_")])
        states = tuple(arrays[f"states_{i}"] for i in range(n))
        actions = tuple(arrays[f"actions_{i}"] for i in range(n))
    return Episodes(
        source=path,
        format=TOY_NAME,
        ids=tuple(f"episode_{i}" for i in range(n)),
        indices=tuple(range(n)),
        states=states,
        actions=actions,
        state_features=("states",),
        action_features=("actions",),
        action_names=tuple(f"a{j}" for j in range(actions[0].shape[1])),
        fps=fps if fps is not None else 10.0,
    )


def write_toy(path: Path, lengths: Sequence[int], seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    arrays = {}
    for i, steps in enumerate(lengths):
        arrays[f"states_{i}"] = rng.normal(size=(steps, 4)).cumsum(axis=0)
        arrays[f"actions_{i}"] = rng.normal(size=(steps, 3))
    np.savez(path, **arrays)


TOY_NAME = "toy_npz"
TOY = register_format(DatasetFormat(TOY_NAME, read_toy, keep_list="drop_list"))
