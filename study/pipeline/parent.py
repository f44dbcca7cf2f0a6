"""A sweep's worker dies with the sweep: once the process that launched it is gone, it stops.

Loky workers (`hydra/launcher=batched`) do not watch their parent: after the sweep is killed
(SIGKILL, the OOM killer, a closed terminal's process group spared) each would finish its group
and write results nobody asked for, into folders a new sweep may be resuming. `watch` starts a
thread that ends this process as soon as its parent is replaced (the kernel re-parents an orphan),
and `gone` is asked again just before a job commits its result, closing the gap between two polls.
"""

from __future__ import annotations

import logging
import os
import threading

log = logging.getLogger(__name__)
POLL_S = 0.2  # how often the watchdog looks: a job writes a file in far less than a poll, see `gone`
_parent: int | None = None  # the pid this process serves, once `watch` is called


def gone() -> bool:
    """Whether the parent this process was told to serve is no longer its parent."""
    return _parent is not None and os.getppid() != _parent


def watch(parent: int, poll_s: float = POLL_S) -> None:
    """End this process (exit status 1, no cleanup: the job's lock goes with it) when `parent` stops
    being its parent. Called once per worker; later calls for the same parent do nothing."""
    global _parent
    if _parent == parent:
        return
    if os.getppid() != parent:  # already orphaned before the first job: start nothing
        os._exit(1)
    _parent = parent
    threading.Thread(target=_watchdog, args=(poll_s,), name="parent-watchdog", daemon=True).start()


def _watchdog(poll_s: float) -> None:
    event = threading.Event()
    while not event.wait(poll_s):
        if gone():
            log.error("the sweep (pid %s) is gone: this worker stops, its job unfinished", _parent)
            os._exit(1)  # not sys.exit: the main thread is busy in a job and would run on
