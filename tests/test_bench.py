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
