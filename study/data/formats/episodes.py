"""Episodes read from a dataset file, in the form the metrics see, and the error a bad file raises.

A reader turns a LeRobot or robomimic dataset into `Episodes`: per episode one
(T, d_s) state array and one (T, d_a) action array, chosen by feature name,
in the order of the episodes' indices. Every problem a reader finds (a missing
file, column or feature, an empty episode, NaNs, states and actions of
different lengths) is a `DatasetError` whose message names the file, the
episode and the fix, raised before anything is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from study.data.demos import DemoView


class DatasetError(ValueError):
    """A dataset that cannot be read as episodes; the message says where and how to fix it."""


def dataset_error(file: Path | str, problem: str, fix: str, episode: str | int | None = None) -> DatasetError:
    """`<file>, episode <e>: <problem>; <fix>`: one message format for every reader."""
    where = str(file) if episode is None else f"{file}, episode {episode}"
    return DatasetError(f"{where}: {problem}; {fix}")


def feature_list(value: str | Sequence[str] | None, default: Sequence[str]) -> tuple[str, ...]:
    """A feature selection as a tuple: one name, a list of names, or the format's default."""
    if value is None:
        return tuple(default)
    names = (value,) if isinstance(value, str) else tuple(str(v) for v in value)
    if not names:
        raise ValueError("a feature selection needs at least one name")
    return names


@dataclass(frozen=True)
class Episodes:
    """States and actions of every episode of one dataset, in episode-index order."""

    source: Path
    format: str
    ids: tuple[str, ...]  # as the format names them: "12" (LeRobot episode_index), "demo_12" (robomimic)
    indices: tuple[int, ...]  # the episode's integer index in its format
    states: tuple[np.ndarray, ...]  # (T, d_s) each
    actions: tuple[np.ndarray, ...]  # (T, d_a) each
    state_features: tuple[str, ...]  # the features concatenated into a state, in column order
    action_features: tuple[str, ...]
    action_names: tuple[str, ...]  # one name per action column (for plots)
    fps: float | None  # frames per second if the dataset records it
    state_names: tuple[str, ...] = ()  # one name per state column, where the format names them

    def __post_init__(self) -> None:
        n = len(self.ids)
        if not n == len(self.indices) == len(self.states) == len(self.actions):
            raise ValueError("ids, indices, states and actions must have one entry per episode")
        if len(set(self.ids)) != n:
            raise ValueError("episode ids must be unique")
        if self.state_names and n and len(self.state_names) != self.states[0].shape[1]:
            raise ValueError("state_names must name every state column")

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def n_frames(self) -> int:
        return int(sum(len(s) for s in self.states))

    def views(self) -> list[DemoView]:
        """The read-only views a metric scores, one per episode, in `ids` order."""
        return [DemoView(s, a) for s, a in zip(self.states, self.actions, strict=True)]


def as_columns(values: np.ndarray) -> np.ndarray:
    """A per-step array as (T, d): a 1-D series becomes one column, (T, a, b) is flattened."""
    values = np.asarray(values)
    if values.ndim == 1:
        return values[:, None]
    return values.reshape(len(values), int(np.prod(values.shape[1:])))


def check_episode(
    file: Path | str, episode: str | int, states: np.ndarray, actions: np.ndarray, what: tuple[str, str]
) -> None:
    """Reject an empty episode, states and actions of different lengths, or non-finite values.

    `what` names the state and the action features, as the user selected them.
    """
    if len(states) != len(actions):
        raise dataset_error(
            file,
            f"{what[0]} has {len(states)} steps but {what[1]} has {len(actions)}",
            "every step needs both a state and an action: fix or drop this episode",
            episode,
        )
    if len(states) == 0:
        raise dataset_error(
            file, "the episode has length 0", "drop the empty episode from the dataset", episode
        )
    for name, values in zip(what, (states, actions), strict=True):
        bad = ~np.isfinite(values)
        if bad.any():
            step, column = (int(i) for i in np.argwhere(bad)[0])
            raise dataset_error(
                file,
                f"{name} holds {values[step, column]} at step {step}, column {column} "
                f"({int(bad.sum())} non-finite values in all)",
                "metrics need finite numbers: repair or drop this episode",
                episode,
            )


HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"  # the first 8 bytes of every HDF5 file


def is_hdf5(path: Path) -> bool:
    """Whether the file is HDF5 (a robomimic file), whatever its suffix."""
    with Path(path).open("rb") as f:
        return f.read(len(HDF5_SIGNATURE)) == HDF5_SIGNATURE
