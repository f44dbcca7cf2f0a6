"""The dataset cache: shared by key, rebuilt when corrupt or stale, never silently reused."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from study.data.cache import cached_dataset
from study.data.defects import DefectParams, make_dataset
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

from .conftest import SUBTLE


def _build(calls: list[int], seed: int = 1):
    def build():
        calls.append(seed)
        return make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 20, seed)

    return build


def test_a_key_is_built_once_then_loaded(tmp_path: Path) -> None:
    calls: list[int] = []
    first = cached_dataset(tmp_path, "subtle", {"seed": 1}, _build(calls))
    again = cached_dataset(tmp_path, "subtle", {"seed": 1}, _build(calls))
    assert calls == [1] and again.ids == first.ids
    np.testing.assert_array_equal(again.demos[0].actions, first.demos[0].actions)
    cached_dataset(tmp_path, "subtle", {"seed": 2}, _build(calls, seed=2))  # another key: another entry
    assert calls == [1, 2] and len(list(tmp_path.glob("*.npz"))) == 2


def test_a_corrupt_entry_is_rebuilt(tmp_path: Path, caplog) -> None:
    calls: list[int] = []
    cached_dataset(tmp_path, "subtle", {"seed": 1}, _build(calls))
    [entry] = tmp_path.glob("*.npz")
    data = bytearray(entry.read_bytes())
    data[len(data) // 2] ^= 0xFF
    entry.write_bytes(bytes(data))
    rebuilt = cached_dataset(tmp_path, "subtle", {"seed": 1}, _build(calls))
    assert calls == [1, 1] and "corrupt" in caplog.text
    assert rebuilt.ids == make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 20, 1).ids
    entry.with_suffix(".sha256").unlink()  # a missing checksum is no better than a wrong one
    cached_dataset(tmp_path, "subtle", {"seed": 1}, _build(calls))
    assert calls == [1, 1, 1]
