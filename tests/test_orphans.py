"""A batched sweep's loky workers die with it: after the sweep is SIGKILLed (the OOM killer, a node's
watchdog), none of them finishes its group or writes a result into folders a new sweep may resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from study.pipeline import layout
from tests.conftest import ENV, PROJECT_ROOT

# Four groups of three trained jobs on two workers: when the first job starts, every worker has a
# group of several seconds ahead of it.
SWEEP = (
    "-m",
    "metric=knn,oracle,none",
    "seed=0,1,2,3",
    "regime=structural",
    "scale=smoke",
    "rerun=off",
    "hydra/launcher=batched",
    "hydra.launcher.n_jobs=2",
    "hydra.launcher.group_size=3",
)


def _children(pid: int) -> set[int]:
    """Every live descendant of `pid`, from /proc."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    """Running, not a zombie left for a parent that does not reap (pid 1 in some containers)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _wait_for(predicate, timeout_s: float) -> bool:  # noqa: ANN001  # a no-argument callable
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def test_workers_stop_and_write_nothing_once_the_sweep_is_killed(tmp_path: Path) -> None:
    command = [sys.executable, "-m", "study.run", *SWEEP, f"paths.outputs={tmp_path}"]
    log = (tmp_path / "sweep.log").open("w")
    sweep = subprocess.Popen(command, cwd=PROJECT_ROOT, env=ENV, stdout=log, stderr=subprocess.STDOUT)
    runs, workers = layout.runs_dir(tmp_path), set()
    try:
        started = _wait_for(lambda: any(runs.rglob(layout.CONFIG)) if runs.is_dir() else False, 240)
        assert started, (tmp_path / "sweep.log").read_text()[-3000:]
        workers = _children(sweep.pid)
        assert len(workers) >= 2, "the loky workers are the sweep's children"
        os.kill(sweep.pid, signal.SIGKILL)
        sweep.wait(timeout=30)
        results = set(runs.rglob(layout.RESULT))

        assert _wait_for(lambda: not any(_alive(pid) for pid in workers), 10), (
            f"workers alive 10 s after the sweep was killed: {sorted(p for p in workers if _alive(p))}"
        )
        time.sleep(2)  # a worker that lived on would be writing now
        assert set(runs.rglob(layout.RESULT)) == results, "a result written after the sweep was killed"
        assert len(list(runs.rglob(layout.CONFIG))) < 12, "the sweep was killed before it finished"
    finally:
        for pid in workers | {sweep.pid}:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
        log.close()
