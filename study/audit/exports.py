"""The keep-list in the forms the datasets' own tools take.

robomimic trains on a subset through a filter key (`config.train.hdf5_filter_key`)
and validates on another (`hdf5_validation_filter_key`, robomimic >= 0.3), and
asserts the two share no demo. So the audit's mask/<key> lists the kept demos
outside mask/valid (the split robomimic's `split_train_val.py` writes), and for
every other split pair <X>_train / <X>_valid in the file, mask/<key>_<X>_train
lists the kept demos of <X>_train. The masks go into one curated copy per
audited file (every audit of it adds its own keys), or into the file itself.

LeRobot edits datasets with `lerobot-edit-dataset`: we write the episode
indices to drop as JSON and print its `delete_episodes` command.
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
import shutil
import stat
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import h5py

from study.atomic import atomic_path, write_text
from study.audit.config import ExportConfig
from study.data.formats import dataset_error, filter_keys
from study.data.formats.robomimic import demo_names, write_masks

log = logging.getLogger("study.audit")

VALID, TRAIN = "valid", "train"  # robomimic's split names: <filter_key>_train / <filter_key>_valid
SOURCE_ATTR = "demo_audit_source"  # on the copy's root: the file it copies and that file's size and mtime


def write_drop_list(path: Path, drop: Sequence[int]) -> None:
    """The LeRobot episode indices to drop, as a JSON list."""
    write_text(path, json.dumps([int(i) for i in drop]) + "\n")


def split_keys(key: str, kept: Sequence[str], masks: Mapping[str, Sequence[str]]) -> dict[str, list[str]]:
    """The audit's masks of one metric: `key` (kept minus mask/valid), and `key`_<X>_train per split pair."""
    valid = set(masks.get(VALID, ()))
    out = {key: [d for d in kept if d not in valid]}
    for name in sorted(masks):
        prefix = name.removesuffix(TRAIN)
        if name.endswith(TRAIN) and prefix + VALID in masks and (prefix == "" or prefix.endswith("_")):
            train, held_out = set(masks[name]), set(masks[prefix + VALID])
            out[f"{key}_{name}"] = [d for d in kept if d in train and d not in held_out]
    return out


def check_writable(source: Path, cfg: ExportConfig) -> None:
    """in_place needs a writable file: found before scoring, not after scores.csv is written."""
    if cfg.robomimic != "in_place":
        return
    mode = source.stat().st_mode
    if not os.access(source, os.W_OK) or not mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH):
        raise dataset_error(
            source,
            "export.robomimic=in_place, but the file is read-only",
            "make it writable (chmod u+w), or write the masks into a copy with export.robomimic=copy",
        )


def write_filter_keys(
    source: Path, kept: Mapping[str, Sequence[str]], cfg: ExportConfig, copy_to: Path
) -> dict[str, object] | None:
    """The masks of every metric in `kept` (metric -> kept demos) in the curated copy, the file, or nowhere.

    Returns the file written, the keys by metric, and how many kept demos each main key
    leaves to robomimic's validation split.
    """
    if cfg.robomimic == "off":
        return None
    existing = filter_keys(source)
    planned: dict[str, list[str]] = {}
    keys: dict[str, list[str]] = {}
    for metric, demos in kept.items():
        masks = split_keys(cfg.mask_name(metric), demos, existing)
        planned |= masks
        keys[metric] = [f"mask/{k}" for k in masks]
    target = source if cfg.robomimic == "in_place" else copy_to
    rebuilt: dict[str, dict[str, str]] = {}
    with _locked(target.parent):
        if target != source:
            rebuilt = _ensure_copy(source, target, set(planned))
        write_masks(target, planned)
    valid = set(existing.get(VALID, ()))
    return {
        "file": str(target),
        "rebuilt_copy": rebuilt or None,  # the earlier copy's masks: carried over or dropped, and why
        "keys": keys,
        "validation_key": f"mask/{VALID}" if VALID in existing else None,
        "left_to_validation": {m: sum(d in valid for d in demos) for m, demos in kept.items()},
    }


def _signature(path: Path) -> str:
    info = path.stat()
    return json.dumps([str(path.resolve()), info.st_size, info.st_mtime_ns])


def _ensure_copy(source: Path, copy: Path, rewritten: set[str]) -> dict[str, dict[str, str]]:
    """Copy `source` to `copy` unless `copy` already is a copy of this very version of it.

    A copy of an earlier version is rebuilt, and the masks earlier audits wrote into it are not lost
    without a word: each one whose demos all still exist is carried over, the others are dropped;
    both are logged (a carried mask was ranked on the earlier version: rerun its audit to refresh it).
    Returns {"carried": {key: why}, "dropped": {key: why}}, empty when nothing was rebuilt."""
    earlier: dict[str, list[str]] = {}
    if copy.is_file():
        with h5py.File(copy, "r") as f:
            if f.attrs.get(SOURCE_ATTR) == _signature(source):
                return {}
        own = set(filter_keys(source))  # the source's own masks come with the new copy
        earlier = {k: v for k, v in filter_keys(copy).items() if k not in own and k not in rewritten}
    with atomic_path(copy) as tmp:
        shutil.copyfile(source, tmp)
        with h5py.File(tmp, "a") as f:
            f.attrs[SOURCE_ATTR] = _signature(source)
            demos = set(demo_names(f, tmp))
        carried = {k: v for k, v in earlier.items() if set(v) <= demos}
        write_masks(tmp, carried)
    report: dict[str, dict[str, str]] = {"carried": {}, "dropped": {}}
    for key, listed in earlier.items():
        if key in carried:
            why = f"ranked on the earlier version of {source.name}: rerun its audit to refresh it"
            report["carried"][f"mask/{key}"] = why
            log.warning("curated copy rebuilt (%s changed): mask/%s carried over, %s", source.name, key, why)
        else:
            gone = sorted(set(listed) - demos)
            why = f"lists {len(gone)} demo(s) the file no longer has ({', '.join(gone[:3])})"
            report["dropped"][f"mask/{key}"] = why
            log.warning("curated copy rebuilt (%s changed): mask/%s dropped, %s", source.name, key, why)
    return report if earlier else {}


@contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """An exclusive lock on `folder`: two audits of one file never write its copy at once."""
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)
