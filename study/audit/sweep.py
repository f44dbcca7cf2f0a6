"""Hydra callback of an audit sweep (`python -m study.audit -m ...`): every job runs, failures are counted.

A failing audit writes nothing, so a sweep in which no audit succeeded leaves
nothing either: Hydra's multirun.yaml (written before the first job) is put
back as it was, and the folders it made are removed. A sweep with a failed
job exits with status 1 after the others have run.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger("study.audit")

MULTIRUN_FILE = "multirun.yaml"
OK = "ok"  # what the audit's task function returns for an audit that wrote its results


class AuditSweep(Callback):
    def __init__(self, outputs: str) -> None:
        self.outputs = Path(outputs)
        self.statuses: list[bool] = []
        self.previous: bytes | None = None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self.statuses = []
        earlier = Path(config.hydra.sweep.dir) / MULTIRUN_FILE
        self.previous = earlier.read_bytes() if earlier.is_file() else None

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        ok = job_return.status == JobStatus.COMPLETED and job_return.return_value == OK
        self.statuses.append(ok)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        if not any(self.statuses):
            self._undo(Path(config.hydra.sweep.dir))
        failed = self.statuses.count(False)
        if failed:
            log.error("%d of the %d audits of this sweep failed (messages above)", failed, len(self.statuses))
            raise SystemExit(1)

    def _undo(self, sweep_dir: Path) -> None:
        """Put multirun.yaml back as it was before this sweep; remove the folders left empty."""
        if self.previous is not None:
            (sweep_dir / MULTIRUN_FILE).write_bytes(self.previous)
            return
        (sweep_dir / MULTIRUN_FILE).unlink(missing_ok=True)
        for path in [sweep_dir, *sweep_dir.parents]:
            if not path.is_dir() or any(path.iterdir()):
                return
            path.rmdir()
            if path == self.outputs:
                return
