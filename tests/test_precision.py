"""policy.precision: detection of AMX-BF16, the auto rule, and the fp32 fallback path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from study.bench import precision_check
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


def test_the_precision_check_sweeps_the_named_learner_and_reads_only_its_jobs(tmp_path: Path) -> None:
    command = precision_check.sweep_command(tmp_path, 10, 500, "subtle", "diffusion")
    assert "policy=diffusion" in command and "policy.precision=fp32,bf16" in command
    assert not any(
        a.startswith("policy=") for a in precision_check.sweep_command(tmp_path, 10, 500, "subtle", None)
    )
    saved = pd.DataFrame({"policy": [None, "diffusion", None], "seed": [0, 0, 1]})
    assert precision_check.of_policy(saved, "diffusion").tolist() == [False, True, False]
    assert precision_check.of_policy(saved, None).tolist() == [True, False, True]
    assert precision_check.of_policy(saved, "chunk").tolist() == [True, False, True]  # the default's name


def test_the_precision_check_fails_a_bf16_mean_outside_fp32s_ci() -> None:
    rng = np.random.default_rng(0)
    fp32 = 0.85 + rng.normal(0, 0.01, 10)
    for shift, holds in ((0.0, True), (-0.1, False)):
        rows = [{"seed": s, "precision": "fp32", "success_rate_large": v} for s, v in enumerate(fp32)]
        rows += [
            {"seed": s, "precision": "bf16", "success_rate_large": v + shift} for s, v in enumerate(fp32)
        ]
        table, verdict = precision_check.compare(pd.DataFrame(rows))
        assert verdict is holds
        assert table.loc["bf16 - fp32", "mean success"] == pytest.approx(shift)
