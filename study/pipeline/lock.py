"""One process at a time in a job folder: an exclusive `flock` on `<job>/.lock`.

Two sweeps into one outputs folder then never compute a job twice: a job another process
holds is skipped (the next resume finds it finished), so the sweeps share the work. The
kernel drops a process's locks when it ends, killed or not, so no lock goes stale. The file
itself stays: unlinking it would let a process that opened it just before lock a file that
a later process, creating a fresh one, does not see.

On some NFS mounts `flock` is local to each client or refused (ENOLCK). A refusal is logged once
and the job runs unlocked: two processes may then compute one job, each writing the same numbers
(same config and seed) atomically, and the resume still rests on each job's result check and code
hash (`study.pipeline.run.begin_job`), which need no lock.
"""

from __future__ import annotations

import errno
import fcntl
import logging
import os
from pathlib import Path

from study.pipeline.layout import LOCK

log = logging.getLogger(__name__)
_held: dict[Path, int] = {}  # job folder -> the descriptor holding its lock, in this process
_UNSUPPORTED = (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS)  # a file system without flock
_warned: set[Path] = set()


def try_lock(folder: Path) -> bool:
    """Take `folder`'s lock for this process: True, or False if another process holds it."""
    folder = Path(folder).resolve()
    if folder in _held:
        return True
    fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT, 0o644)  # not inherited by child processes
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return False
    except OSError as error:
        if error.errno not in _UNSUPPORTED:
            os.close(fd)
            raise
        if folder.parent not in _warned:  # once per folder of jobs, not once per job
            _warned.add(folder.parent)
            log.warning("%s: this file system refuses flock (%s); jobs run unlocked", folder.parent, error)
    _held[folder] = fd
    return True


def unlock(folder: Path) -> None:
    """Release `folder`'s lock if this process holds it."""
    fd = _held.pop(Path(folder).resolve(), None)
    if fd is not None:
        os.close(fd)  # closing the one descriptor that holds it releases the flock


def held(folder: Path) -> bool:
    """Whether this process holds `folder`'s lock (or runs it unlocked where flock is refused)."""
    return Path(folder).resolve() in _held
