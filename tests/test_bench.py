"""The training bench's accounting: the matmul-only step does a training step's products."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from study.bench import training
from study.learn import precision
from study.learn.policy import PolicyConfig


def test_stack_matmuls_do_the_products_of_a_training_step(monkeypatch: pytest.MonkeyPatch) -> None:
    config = PolicyConfig(hidden=16, chunk=3, batch_size=8)
    net = training.policy_net(config)
    widths = (11, 16, 16, 21)
    products: list[tuple[int, ...]] = []
    real_bmm = torch.bmm

    def counting_bmm(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        products.append((a.shape[0], a.shape[1], a.shape[2], b.shape[2]))
        return real_bmm(a, b)

    step = precision.stack_matmuls(widths, k=4, batch=8, dtype=torch.float32)
    monkeypatch.setattr(torch, "bmm", counting_bmm)
    step()
    flops = sum(2 * k * m * n * p for k, m, n, p in products)
    # forward + weight gradients for 3 layers, input gradients for the 2 upper layers: 3 x forward
    # minus the first layer's input gradient, which training never computes
    first = 2 * widths[0] * widths[1] * 8 * 4
    assert len(products) == 8
    assert flops == 3 * net.flops_per_sample() * 8 * 4 - first


def test_matmul_ceiling_is_a_positive_time_per_policy_step() -> None:
    seconds = training.matmul_ceiling((11, 16, 16, 7), k=2, batch=8, steps=3, dtype=torch.float32)
    assert np.isfinite(seconds) and seconds > 0


def test_the_policy_class_bench_times_both_learners_on_one_job_each(tmp_path) -> None:
    from study.bench.policy_class import GENERATIVE, bench_policy_classes

    rows = bench_policy_classes(tmp_path, scale="smoke")
    default = next(name for name in rows if name != GENERATIVE)
    assert set(rows) == {default, GENERATIVE}
    assert rows[default]["train_over_default"] == 1.0 and rows[default]["eval_over_default"] == 1.0
    for row in rows.values():
        assert row["train_cpu_s"] > 0 and row["eval_cpu_s"] > 0 and row["n_eval"] == 20  # the smoke sizes
        assert 0.0 <= row["release_signature_share"] <= 1.0
    assert not any(tmp_path.rglob("result.json"))  # the jobs ran in a scratch folder, removed after


def _report(cpu_class: str, step_ms: float) -> dict:
    row = {"ms_per_policy_step": step_ms, "ratio_to_peak": 0.5, "matmul_share_of_step": 0.6}
    return {
        "load": 0.3,
        "precision": {
            "cpu": "Some CPU",
            "cpu_class": cpu_class,
            "auto": "bf16",
            "speedup": 4.2,
            "threshold": 1.5,
        },
        "peaks": {"matmul_fp32_2048_gflops": 119.0, "matmul_bf16_2048_gflops": 489.0},
        "training": {
            "fp32 x9": row | {"speedup_vs_before": 1.1},
            "bf16 x9": row | {"speedup_vs_before": 2.9},
        },
        "job": {"job_cpu_seconds": 9.2, "recording_mb": 12.8},
        "grid": {
            "grid_minutes_2_cores_after": 3.9,
            "grid_minutes_2_cores_before": 8.7,
            "after_stack": "bf16 x9",
            "grid_after_over_before": 0.45,
        },
        "metrics_400_total_seconds": 0.67,
        "profile": {"aten::bmm": 0.4, "other": 0.6},
    }


def test_the_performance_page_keeps_one_section_per_cpu_class(tmp_path) -> None:
    from study.bench import performance

    page = tmp_path / "performance.md"
    performance.write_page(_report("AVX512_BF16", 1.0), page, revision="abc1234")
    performance.write_page(_report("AVX2-only", 5.0), page, revision="def5678")
    performance.write_page(_report("AVX512_BF16", 2.0), page, revision="0123abc")  # rewrites its own only
    text = page.read_text()
    assert text.startswith("# Performance") and text.count("<!-- cpu-class:") == 2
    sections = performance.sections(text)
    assert set(sections) == {"AVX512_BF16", "AVX2-only"}
    assert "0123abc" in sections["AVX512_BF16"] and "abc1234" not in text
    assert "def5678" in sections["AVX2-only"] and "| bf16 x9 | 2 |" in sections["AVX512_BF16"]
    assert "chose **bf16**" in sections["AVX2-only"] and "`aten::bmm` | 40.0%" in sections["AVX512_BF16"]
