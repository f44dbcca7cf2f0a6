"""Atomic writes: the target is the old content, the new content, or absent."""

from __future__ import annotations

from pathlib import Path

import pytest

from study.atomic import atomic_path, write_text


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "result.json"
    write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]


def test_a_successful_write_replaces_and_creates_parents(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b.csv"
    write_text(target, "x")
    write_text(target, "y")
    assert target.read_text() == "y" and [p.name for p in target.parent.iterdir()] == ["b.csv"]
