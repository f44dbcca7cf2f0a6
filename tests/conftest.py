"""Shared fixtures: small datasets built once per test session."""

from __future__ import annotations

import os

import pytest
import torch

os.environ.setdefault("RERUN_ANALYTICS", "0")


# One torch thread, as every job runs: on a shared machine more threads than free cores make each
# training step many times slower, not faster.
torch.set_num_threads(1)

from study.data.defects import DefectParams, RegimeConfig, make_dataset  # noqa: E402
from study.data.demos import Dataset  # noqa: E402
from study.sim.env import SimConfig  # noqa: E402

SUBTLE = RegimeConfig("subtle", ["action_noise", "tremor", "truncation", "detour"], 0.4)
STRUCTURAL = RegimeConfig("structural", ["early_release"], 0.4)


@pytest.fixture(scope="session")
def subtle_pool() -> Dataset:
    return make_dataset(SUBTLE, DefectParams(), SimConfig(), 200, seed=3)


@pytest.fixture(scope="session")
def structural_pool() -> Dataset:
    return make_dataset(STRUCTURAL, DefectParams(), SimConfig(), 200, seed=3)


@pytest.fixture
def one_torch_thread():
    """Torch on one thread, as every job runs (`threads: 1`): tiny models are ~10x slower on two."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
