"""Dataset formats users' tools read and write: LeRobot v3.0 (parquet) and robomimic (HDF5); JIGSAWS is read.

Each format is registered once (`study.data.formats.registry`): `read_episodes` turns any of them
into `Episodes` (states and actions chosen by feature name), the input of `python -m study.audit`;
the writers serve `python -m study.export`. A new format is one module that calls `register_format`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from study.data.formats.episodes import DatasetError, Episodes, dataset_error
from study.data.formats.jigsaws import read_jigsaws
from study.data.formats.lerobot import read_lerobot
from study.data.formats.lerobot_write import lerobot_command
from study.data.formats.registry import DatasetFormat, dataset_format, register_format, registered_formats
from study.data.formats.robomimic import filter_keys, read_robomimic, write_masks

LEROBOT = register_format(
    DatasetFormat("lerobot", read_lerobot, keep_list="drop_list", writes=True, edit_command=lerobot_command)
)
ROBOMIMIC = register_format(
    DatasetFormat("robomimic", read_robomimic, keep_list="filter_keys", masks=True, writes=True)
)
JIGSAWS = register_format(DatasetFormat("jigsaws", read_jigsaws, keep_list="none"))  # read only
FORMATS: tuple[str, ...] = registered_formats(writes=True)  # the formats `study.export` writes


def read_episodes(
    format: str,
    path: Path | str,
    state: str | Sequence[str] | None = None,
    action: str | Sequence[str] | None = None,
    fps: float | None = None,
    **options: object,
) -> Episodes:
    """The episodes of the dataset at `path` in `format` (a registered format's name).

    `fps` overrides the dataset's own frame rate, which is then not read; `options` are the format's
    own (JIGSAWS: task, missing).
    """
    return dataset_format(format).read(Path(path), state, action, fps, **options)


__all__ = [
    "FORMATS",
    "JIGSAWS",
    "LEROBOT",
    "ROBOMIMIC",
    "DatasetError",
    "DatasetFormat",
    "Episodes",
    "dataset_error",
    "dataset_format",
    "filter_keys",
    "read_episodes",
    "read_jigsaws",
    "read_lerobot",
    "read_robomimic",
    "register_format",
    "registered_formats",
    "write_masks",
]
