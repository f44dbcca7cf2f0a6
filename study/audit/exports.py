"""The keep-list in the forms the datasets' own tools take.

robomimic trains on a subset through a filter key (`config.train.hdf5_filter_key`):
we write mask/<name> listing the kept demos, into a copy unless asked to
write in place. LeRobot edits datasets with `lerobot-edit-dataset`: we write
the episode indices to drop as JSON and print its `delete_episodes` command.
"""

from __future__ import annotations

import json
import shlex
from collections.abc import Sequence
from pathlib import Path

from study.atomic import write_text
from study.audit.config import ExportConfig
from study.data.formats import add_filter_key


def lerobot_command(root: Path, name: str, drop: Sequence[int]) -> str:
    """The `lerobot-edit-dataset` line that writes a copy of `root` without the episodes `drop`.

    `--root`/`--new_root` are the input and output folders (lerobot >= 0.4);
    the repo ids only name the datasets locally.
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


def write_drop_list(path: Path, drop: Sequence[int]) -> None:
    """The LeRobot episode indices to drop, as a JSON list."""
    write_text(path, json.dumps([int(i) for i in drop]) + "\n")


def write_filter_key(source: Path, kept: Sequence[str], cfg: ExportConfig, copy_to: Path) -> Path | None:
    """mask/<cfg.filter_key> with the kept demos: in a copy at `copy_to`, in `source`, or nowhere."""
    if cfg.robomimic == "off":
        return None
    return add_filter_key(source, cfg.filter_key, kept, None if cfg.robomimic == "in_place" else copy_to)
