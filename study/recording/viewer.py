"""Open a Rerun viewer on a finished recording, where this machine has a display."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path


def _has_display() -> bool:
    if sys.platform != "linux":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_viewer(path: Path) -> None:
    """Open a Rerun viewer on the finished file; warn instead of failing when that is impossible."""
    if not _has_display():
        warnings.warn(
            f"rerun=spawn: no display, not opening a viewer; the recording is at {path}", stacklevel=2
        )
        return
    cli = Path(sys.executable).parent / "rerun"
    cmd = [str(cli)] if cli.exists() else [sys.executable, "-m", "rerun"]
    try:
        subprocess.Popen(
            [*cmd, str(path)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    except OSError as error:
        warnings.warn(
            f"rerun=spawn: could not start a viewer ({error}); the recording is at {path}", stacklevel=2
        )
