"""policy.precision: the measured auto rule per CPU class, its cache and lock, and the fp32 path."""

from __future__ import annotations

import json
import time
from concurrent.futures import ThreadPoolExecutor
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
from study.testbed import NumpyTestbed

from .conftest import SUBTLE

SHORT = {"steps": 40, "warmup_steps": 5}


def test_flags_come_from_cpuinfo(tmp_path: Path) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor : 0\nflags : fpu sse avx512f amx_tile amx_bf16\n\nprocessor : 1\n")
    assert {"amx_bf16", "avx512f"} <= precision.cpu_flags(info)
    assert precision.cpu_flags(tmp_path / "missing") == set()


# Probe timings (CPU s of the learner's stacked matmuls, fp32 then bf16) of each CPU class, as measured:
# a Xeon with AMX-BF16 (~6x), a Zen 5 EPYC with AVX512_BF16 (4.7x, docs/performance.md), a Zen 3
# EPYC with AVX2 only (bf16 converted, ~11x slower).
CLASSES = {
    "AMX-BF16": (precision.Probe(0.030, 0.005), "bf16"),
    "AVX512_BF16": (precision.Probe(0.033, 0.007), "bf16"),
    "AVX2-only": (precision.Probe(0.045, 0.50), "fp32"),
    "just under the bar": (precision.Probe(0.0149, 0.010), "fp32"),
    "at the bar": (precision.Probe(0.015, 0.010), "bf16"),
}


@pytest.mark.parametrize("name", list(CLASSES))
def test_auto_takes_bf16_where_it_multiplies_at_least_1_5x_faster(name: str) -> None:
    probe, expected = CLASSES[name]
    assert precision.decide(probe) == expected
    assert precision.resolve_precision("auto", auto=lambda: precision.decide(probe)) == expected
    for choice in ("fp32", "bf16"):  # an explicit choice is kept on any CPU
        assert precision.resolve_precision(choice, auto=lambda: precision.decide(probe)) == choice


def test_the_cpu_class_is_read_from_the_flags() -> None:
    assert precision.cpu_class({"avx2", "avx512_bf16", "amx_bf16"}) == "AMX-BF16"
    assert precision.cpu_class({"avx2", "avx512f", "avx512_bf16"}) == "AVX512_BF16"
    assert precision.cpu_class({"avx2", "avx512f"}) == "AVX2-only"


def test_the_decision_is_measured_once_per_machine_and_cached(tmp_path: Path, monkeypatch) -> None:
    calls: list[int] = []

    def probe() -> precision.Probe:
        calls.append(1)
        return CLASSES["AVX512_BF16"][0]

    first = precision.decided(probe, cache=tmp_path)
    assert first["precision"] == "bf16" and first["speedup"] == pytest.approx(0.033 / 0.007, abs=1e-3)
    assert precision.decided(probe, cache=tmp_path) == first and len(calls) == 1  # read back, not measured
    monkeypatch.setattr(precision.metadata, "version", lambda name: "9.9.9")  # another torch: measured anew
    assert precision.decided(lambda: CLASSES["AVX2-only"][0], cache=tmp_path)["precision"] == "fp32"
    assert len(json.loads((tmp_path / "precision.json").read_text())) == 2  # both machines kept
    (tmp_path / "precision.json").write_text("{not json")  # a corrupt cache is measured again and rewritten
    assert precision.decided(probe, cache=tmp_path)["precision"] == "bf16" and len(calls) == 2
    assert json.loads((tmp_path / "precision.json").read_text())


def test_processes_that_ask_at_once_share_one_probe(tmp_path: Path) -> None:
    """A lock on the cache: the first caller measures, the others wait and read its decision."""
    calls: list[int] = []

    def slow_probe() -> precision.Probe:
        calls.append(1)
        time.sleep(0.3)
        return CLASSES["AMX-BF16"][0]

    with ThreadPoolExecutor(4) as pool:
        records = list(pool.map(lambda _: precision.decided(slow_probe, cache=tmp_path), range(4)))
    answers = [record["precision"] for record in records]
    assert answers == ["bf16"] * 4 and len(calls) == 1


def test_the_probe_times_both_dtypes_on_one_thread() -> None:
    threads = torch.get_num_threads()
    probe = precision.measure(rounds=1)
    assert probe.fp32_s > 0 and probe.bf16_s > 0 and torch.get_num_threads() == threads


def test_a_bad_precision_is_rejected_with_the_key() -> None:
    with pytest.raises(ValueError, match="policy.precision='fp16' is out of range"):
        PolicyConfig(precision="fp16")
    with pytest.raises(ValueError, match="policy.precision"):
        precision.resolve_precision("half")


def test_auto_where_bf16_is_slow_trains_in_fp32(monkeypatch: pytest.MonkeyPatch) -> None:
    pool = make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 30, seed=5)
    demos = pool.by_id(pool.ids[:10])
    monkeypatch.setattr(precision, "auto_precision", lambda: "fp32")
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
