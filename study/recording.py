"""Rerun recording of a job (placeholder until the recording module lands)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def write_recording(path: Path, **_: Any) -> None:
    raise NotImplementedError("recording not written yet; run with rerun=off")
