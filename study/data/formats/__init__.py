"""Dataset formats users' tools read and write: LeRobot v3.0 (parquet) and robomimic (HDF5).

`read_episodes` turns either into `Episodes` (states and actions chosen by
feature name), the input of `python -m study.audit`; the writers serve
`python -m study.export`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from study.data.formats.episodes import DatasetError, Episodes, dataset_error
from study.data.formats.lerobot import read_lerobot
from study.data.formats.robomimic import filter_keys, read_robomimic, write_masks

READERS = {"lerobot": read_lerobot, "robomimic": read_robomimic}
FORMATS: tuple[str, ...] = tuple(READERS)


def read_episodes(
    format: str,
    path: Path | str,
    state: str | Sequence[str] | None = None,
    action: str | Sequence[str] | None = None,
    fps: float | None = None,
) -> Episodes:
    """The episodes of the dataset at `path` in `format` ("lerobot" or "robomimic").

    `fps` overrides the dataset's own frame rate, which is then not read.
    """
    if format not in READERS:
        raise ValueError(f"dataset.format={format!r} is not a known format: allowed {' | '.join(FORMATS)}")
    return READERS[format](Path(path), state, action, fps)


__all__ = [
    "FORMATS",
    "DatasetError",
    "Episodes",
    "dataset_error",
    "filter_keys",
    "read_episodes",
    "read_lerobot",
    "read_robomimic",
    "write_masks",
]
