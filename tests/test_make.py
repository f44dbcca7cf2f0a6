"""Make targets that check their input before starting anything."""

from __future__ import annotations

import subprocess
from pathlib import Path

from study.pipeline.config import PROJECT_ROOT


def test_make_view_names_a_folder_without_a_recording_before_opening_the_viewer(tmp_path: Path) -> None:
    run = subprocess.run(
        ["make", "--no-print-directory", "view", f"RUN={tmp_path}"],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode != 0
    assert f"no recording in {tmp_path}" in run.stdout + run.stderr
