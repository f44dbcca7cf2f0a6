"""Atomic file writes: write a temporary sibling, then rename it onto the target.

A reader, or the next run after a job killed midway, never sees half a file:
the target holds the old content, the new content, or nothing. A write that fails for want of
space or permission is told in one line (`write_problem`): the path, the free space there, the fix.
"""

from __future__ import annotations

import errno
import os
import shutil
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

FULL = (errno.ENOSPC, errno.EDQUOT)
UNWRITABLE = (errno.EROFS, errno.EACCES, errno.EPERM)
WRITE_ERRORS = (*FULL, *UNWRITABLE, errno.EIO)


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path beside `path`; it replaces `path` only if the block succeeds."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.part")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as err:
        if err.filename is None:  # a writer deep inside (torch.save, to_parquet) may name no file
            err.filename = str(path)
        raise
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


@contextmanager
def atomic_dir(path: Path) -> Iterator[Path]:
    """Yield a temporary folder beside `path`; it replaces `path` only if the block succeeds.

    The swap is two renames: a reader sees the old folder, the new one, or for
    an instant none, never a half-written one.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tag = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
    tmp, old = path.with_name(f".{path.name}.{tag}.part"), path.with_name(f".{path.name}.{tag}.old")
    tmp.mkdir()
    try:
        yield tmp
        if path.exists():
            os.replace(path, old)
        os.replace(tmp, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.rmtree(old, ignore_errors=True)


def _free_space(path: Path) -> str:
    """Free space on the file system holding `path` (its nearest existing folder), for a person."""
    for folder in (path, *path.parents):
        try:
            free = shutil.disk_usage(folder).free
        except OSError:
            continue
        for unit in ("B", "KiB", "MiB", "GiB"):
            if free < 1024 or unit == "GiB":
                return f"{free:.0f} {unit}" if unit == "B" else f"{free:.1f} {unit}"
            free /= 1024
    return "unknown"


def write_problem(error: BaseException) -> str | None:
    """One line for a write refused for want of space or permission, found anywhere in the chain of
    `error`'s causes: the path, the free space there, the fix. None for any other error."""
    while error is not None and not (isinstance(error, OSError) and error.errno in WRITE_ERRORS):
        error = error.__cause__ or error.__context__
    if error is None:
        return None
    if error.filename is None:
        return (
            f"cannot write a file: {error.strerror or error}; check the disk and the outputs folder's rights"
        )
    path = Path(str(error.filename))
    if error.errno in FULL:
        fix = "free some space there, or write the outputs elsewhere (paths.outputs=... or --outputs ...)"
    elif error.errno in UNWRITABLE:
        fix = "make that folder writable, or write the outputs elsewhere (paths.outputs=... or --outputs ...)"
    else:
        fix = "check that disk (a full or failing disk), or write the outputs elsewhere"
    verb = "no permission for" if error.errno in (errno.EACCES, errno.EPERM) else "cannot write"
    return f"{verb} {path}: {error.strerror or error} ({_free_space(path)} free there); {fix}"
