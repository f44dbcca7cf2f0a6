"""Dataset formats users' tools read and write: LeRobot v3.0 (parquet) and robomimic (HDF5); JIGSAWS is read.

`read_episodes` turns either into `Episodes` (states and actions chosen by
feature name), the input of `python -m study.audit`; the writers serve
`python -m study.export`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from study.data.formats.episodes import DatasetError, Episodes, dataset_error
from study.data.formats.jigsaws import read_jigsaws
from study.data.formats.lerobot import read_lerobot
from study.data.formats.robomimic import filter_keys, read_robomimic, write_masks

READERS = {"lerobot": read_lerobot, "robomimic": read_robomimic, "jigsaws": read_jigsaws}
FORMATS: tuple[str, ...] = tuple(READERS)


def read_episodes(
    format: str,
    path: Path | str,
    state: str | Sequence[str] | None = None,
    action: str | Sequence[str] | None = None,
    fps: float | None = None,
    **options: object,
) -> Episodes:
    """The episodes of the dataset at `path` in `format` ("lerobot", "robomimic" or "jigsaws").

    `fps` overrides the dataset's own frame rate, which is then not read; `options` are the format's
    own (JIGSAWS: task, missing).
    """
    if format not in READERS:
        raise ValueError(f"dataset.format={format!r} is not a known format: allowed {' | '.join(FORMATS)}")
    return READERS[format](Path(path), state, action, fps, **options)


__all__ = [
    "FORMATS",
    "DatasetError",
    "Episodes",
    "dataset_error",
    "filter_keys",
    "read_episodes",
    "read_jigsaws",
    "read_lerobot",
    "read_robomimic",
    "write_masks",
]
