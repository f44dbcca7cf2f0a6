"""Behaviour cloning: a three-layer MLP from observation to action, in PyTorch."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from study.checks import require_all
from study.data.demos import Demo
from study.learn.precision import PRECISIONS


@dataclass
class PolicyConfig:
    """Training choices; `conf/policy/mlp.yaml` gives the reason for each."""

    hidden: int = 256
    lr: float = 3e-4
    weight_decay: float = 0.0
    batch_size: int = 512
    steps: int = 3000
    warmup_steps: int = 100
    std_floor: float = 1e-3
    precision: str = "auto"  # matmul precision: auto (bf16 on AMX, else fp32), fp32, bf16; see precision.py

    def __post_init__(self) -> None:
        rules = {key: (getattr(self, key) >= 1, ">= 1") for key in ("hidden", "batch_size", "steps")}
        rules |= {
            "lr": (self.lr > 0, "> 0"),
            "weight_decay": (self.weight_decay >= 0, ">= 0"),
            "warmup_steps": (self.warmup_steps >= 0, ">= 0"),
            "std_floor": (self.std_floor > 0, "> 0 (it divides by the larger of it and each channel's std)"),
            "precision": (self.precision in PRECISIONS, " | ".join(PRECISIONS)),
        }
        require_all("policy", self, rules)


class Normalizer(nn.Module):
    """Per-dimension affine map fitted to the training set (stored as buffers)."""

    def __init__(self, data: np.ndarray, std_floor: float) -> None:
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(data.mean(0), dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(np.maximum(data.std(0), std_floor), dtype=torch.float32))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def inverse(self, y: torch.Tensor) -> torch.Tensor:
        return y * self.std + self.mean


class MLPPolicy(nn.Module):
    """obs -> Linear-ReLU-Linear-ReLU-Linear -> action, normalised both ends."""

    def __init__(self, obs: np.ndarray, actions: np.ndarray, config: PolicyConfig) -> None:
        super().__init__()
        self.obs_norm = Normalizer(obs, config.std_floor)
        self.act_norm = Normalizer(actions, config.std_floor)
        h = config.hidden
        self.net = nn.Sequential(
            nn.Linear(obs.shape[1], h), nn.ReLU(), nn.Linear(h, h), nn.ReLU(), nn.Linear(h, actions.shape[1])
        )

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Normalised action prediction (what the loss compares)."""
        return self.net(self.obs_norm(obs))

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        x = torch.as_tensor(obs, dtype=torch.float32)
        return self.act_norm.inverse(self(x)).numpy().astype(np.float64)

    def flops_per_sample(self) -> int:
        """Multiply-adds x2 of one forward pass; a training step costs ~3x this."""
        return sum(2 * m.in_features * m.out_features for m in self.net if isinstance(m, nn.Linear))


@dataclass
class TrainResult:
    policy: MLPPolicy
    losses: np.ndarray  # (steps,) training loss per step
    seconds: float  # trained in a stack of K: this policy's share, 1/K of the stack's time
    samples: int
    group_size: int = 1  # how many policies were trained in the same stack


def training_arrays(demos: list[Demo]) -> tuple[np.ndarray, np.ndarray]:
    return np.concatenate([d.observations for d in demos]), np.concatenate([d.actions for d in demos])


def train_policy(
    demos: list[Demo],
    config: PolicyConfig,
    seed: int,
    on_progress: Callable[[int], None] | None = None,
) -> TrainResult:
    """Fit an MLP by MSE on normalised actions; deterministic for a seed on CPU.

    The one training path is the stacked one (`study.learn.batched`), here with a
    single policy: a policy trained alone and the same policy trained beside
    others give the same numbers. `on_progress(n)` reports n more steps done.
    """
    from study.learn.batched import train_policies  # it builds on this module

    outcome = train_policies([demos], config, [seed], on_progress)[0]
    if isinstance(outcome, FloatingPointError):
        raise outcome
    return outcome


def _warmup_cosine(config: PolicyConfig) -> Callable[[int], float]:
    def factor(step: int) -> float:
        if step < config.warmup_steps:
            return (step + 1) / config.warmup_steps
        done = (step - config.warmup_steps) / max(1, config.steps - config.warmup_steps)
        return 0.5 * (1 + math.cos(math.pi * min(done, 1.0)))

    return factor
