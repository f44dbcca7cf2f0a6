"""policy.precision: detection of AMX-BF16, the auto rule, and the fp32 fallback path."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from study.data.defects import DefectParams, make_dataset
from study.learn import precision
from study.learn.batched import train_policies
from study.learn.policy import PolicyConfig
from study.sim.env import SimConfig

from .conftest import SUBTLE

SHORT = {"steps": 40, "warmup_steps": 5}


def test_flags_come_from_cpuinfo(tmp_path: Path) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor : 0\nflags : fpu sse avx512f amx_tile amx_bf16\n\nprocessor : 1\n")
    assert {"amx_bf16", "avx512f"} <= precision.cpu_flags(info)
    assert precision.cpu_flags(tmp_path / "missing") == set()


def test_auto_is_bf16_only_with_amx() -> None:
    assert precision.resolve_precision("auto", amx=True) == "bf16"
    assert precision.resolve_precision("auto", amx=False) == "fp32"
    for choice in ("fp32", "bf16"):  # an explicit choice is kept on any CPU
        assert precision.resolve_precision(choice, amx=False) == choice
    assert precision.compute_dtype("auto", amx=False) is torch.float32


def test_a_bad_precision_is_rejected_with_the_key() -> None:
    with pytest.raises(ValueError, match="policy.precision='fp16' is out of range"):
        PolicyConfig(precision="fp16")
    with pytest.raises(ValueError, match="policy.precision"):
        precision.resolve_precision("half")


def test_auto_on_a_cpu_without_amx_trains_in_fp32(monkeypatch: pytest.MonkeyPatch) -> None:
    pool = make_dataset(SUBTLE, DefectParams(), SimConfig(), 30, seed=5)
    demos = pool.by_id(pool.ids[:10])
    monkeypatch.setattr(precision, "has_amx_bf16", lambda: False)
    auto = train_policies([demos], PolicyConfig(precision="auto", **SHORT), [0])[0]
    fp32 = train_policies([demos], PolicyConfig(precision="fp32", **SHORT), [0])[0]
    bf16 = train_policies([demos], PolicyConfig(precision="bf16", **SHORT), [0])[0]
    weights = [r.policy.net[0].weight for r in (auto, fp32, bf16)]
    assert torch.equal(weights[0], weights[1])  # the fallback is the fp32 path itself
    assert not torch.equal(weights[0], weights[2])  # and bf16 really is another path
    assert abs(auto.losses[-1] - bf16.losses[-1]) < 0.05 * fp32.losses[-1] + 1e-3  # that learns the same
