"""The BC policy: the paper's three-layer MLP, from observation frames to an action chunk.

`history` frames in, `chunk` actions out (both 1 is the paper's single-step MLP); with
`tanh` the outputs are bounded to the training actions' range, as in robomimic's BC.
The training loop is `study.learn.train`; the stateful executor of a policy (history
buffer, temporal ensembling of its chunks) is `study.evaluate.control`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch
from torch import nn

from study.checks import require, require_all
from study.learn.precision import PRECISIONS
from study.learn.registry import policy_class, register_policy

# What a policy's network is trained for (PolicyConfig.objective, study.learn.registry): the action
# itself (this module's MLPPolicy), or a flow to it (study.learn.flow).
REGRESSION, FLOW = "regression", "flow"
FLOW_TARGETS = ("velocity", "sample")  # what a flow policy's network outputs (study.learn.flow)


@dataclass
class PolicyConfig:
    """Learner choices; `conf/policy/*.yaml` gives the reason for each."""

    hidden: int = 256
    lr: float = 3e-4
    weight_decay: float = 0.0
    batch_size: int = 512
    steps: int = 3000
    warmup_steps: int = 100
    std_floor: float = 1e-3
    history: int = 1  # observation frames the MLP sees: this step's and history - 1 before it
    chunk: int = 1  # actions predicted per query (ACT's chunk size)
    ensemble_decay: float = 0.01  # temporal ensembling weight exp(-m * i) of a chunk's i-th newest query
    tanh: bool = False  # bound the outputs with tanh to the training actions' range
    ema_decay: float = 0.0  # EMA of the weights (0: off); the EMA weights are the policy
    holdout: float = 0.0  # share of the training demos held out to pick the checkpoint (0: off)
    eval_every: int = 100  # steps between held-out evaluations
    precision: str = "auto"  # matmul precision: auto (bf16 where measured >= 1.5x faster), fp32, bf16
    objective: str = REGRESSION  # the registered policy class: regression (MLP), flow, or <module>:<Class>
    action_steps: int = 0  # 0: query every step and ensemble; n: execute n actions of each chunk open loop
    denoise_steps: int = 10  # flow only: Euler steps from noise to an action chunk at inference
    time_features: int = 16  # flow only: sinusoidal features of the flow time fed to the denoiser
    flow_target: str = "velocity"  # flow only: the network outputs the velocity, or the clean chunk (sample)

    def __post_init__(self) -> None:
        keys = ("hidden", "batch_size", "steps", "history", "chunk", "eval_every", "denoise_steps")
        rules = {key: (getattr(self, key) >= 1, ">= 1") for key in keys}
        rules |= {
            "lr": (self.lr > 0, "> 0"),
            "weight_decay": (self.weight_decay >= 0, ">= 0"),
            "warmup_steps": (self.warmup_steps >= 0, ">= 0"),
            "std_floor": (self.std_floor > 0, "> 0 (it divides by the larger of it and each channel's std)"),
            "ensemble_decay": (0 <= self.ensemble_decay <= 1, "in [0, 1]"),
            "ema_decay": (0 <= self.ema_decay < 1, "in [0, 1)"),
            "holdout": (0 <= self.holdout < 0.5, "in [0, 0.5)"),
            "precision": (self.precision in PRECISIONS, " | ".join(PRECISIONS)),
            "flow_target": (self.flow_target in FLOW_TARGETS, " | ".join(FLOW_TARGETS)),
            "action_steps": (0 <= self.action_steps <= self.chunk, f"in 0..policy.chunk ({self.chunk})"),
            "time_features": (self.time_features >= 2 and self.time_features % 2 == 0, "even and >= 2"),
        }
        require_all("policy", self, rules)
        cls = policy_class(self.objective)
        require(
            not self.tanh or cls.bounded,
            "policy.tanh",
            self.tanh,
            f"false with objective={self.objective} (its outputs are unbounded)",
        )

    def check_horizon(self, horizon: int) -> None:
        """A history or chunk longer than an episode has no training pair to learn from: refused before
        any work, naming the horizon (it trained on padding alone, without a word)."""
        for key in ("history", "chunk"):
            value = getattr(self, key)
            require(
                value <= horizon,
                f"policy.{key}",
                value,
                f"<= the testbed's horizon ({horizon} steps per episode); lower policy.{key}",
            )


class Normalizer(nn.Module):
    """Per-dimension affine map fitted to the training set (stored as buffers).

    `standard`: zero mean, unit std. `range`: the data's [min, max] onto [-1, 1], the space a
    tanh output lives in.
    """

    def __init__(self, data: np.ndarray, floor: float, kind: str = "standard") -> None:
        super().__init__()
        if kind == "range":
            low, high = data.min(0), data.max(0)
            centre, scale = (high + low) / 2, np.maximum((high - low) / 2, floor)
        else:
            centre, scale = data.mean(0), np.maximum(data.std(0), floor)
        self.register_buffer("mean", torch.as_tensor(centre, dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(scale, dtype=torch.float32))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def inverse(self, y: torch.Tensor) -> torch.Tensor:
        return y * self.std + self.mean


@register_policy
class MLPPolicy(nn.Module):
    """frames -> Linear-ReLU-Linear-ReLU-Linear -> action chunk, normalised both ends.

    Built from the single-step training arrays obs (n, d_o) and actions (n, d_a), which fit the
    normalisers; every frame of the history and every action of the chunk shares them.
    It trains on the frames and chunks as they are (no `training_pairs`).
    """

    objective: ClassVar[str] = REGRESSION
    bounded: ClassVar[bool] = True

    @staticmethod
    def training_pairs(seeds: Sequence[int], config: PolicyConfig) -> None:
        return None

    @staticmethod
    def held_out_pairs(
        x: torch.Tensor, y: torch.Tensor, seed: int, config: PolicyConfig
    ) -> tuple[torch.Tensor, torch.Tensor]:
        return x, y

    def __init__(self, obs: np.ndarray, actions: np.ndarray, config: PolicyConfig) -> None:
        super().__init__()
        self.history, self.chunk, self.tanh = config.history, config.chunk, config.tanh
        self.ensemble_decay = config.ensemble_decay  # how its executor weighs overlapping chunks
        self.action_steps = config.action_steps  # or executes open loop (study.evaluate.control)
        self.obs_dim, self.action_dim = obs.shape[1], actions.shape[1]
        self.obs_norm = Normalizer(obs, config.std_floor)
        self.act_norm = Normalizer(actions, config.std_floor, "range" if config.tanh else "standard")
        h = config.hidden
        self.net = nn.Sequential(
            nn.Linear(self.history * self.obs_dim, h),
            nn.ReLU(),
            nn.Linear(h, h),
            nn.ReLU(),
            nn.Linear(h, self.chunk * self.action_dim),
        )

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        """(B, history, d_o) raw frames -> (B, chunk, d_a) normalised prediction (what the loss sees)."""
        out = self.net(self.obs_norm(frames).flatten(1)).view(-1, self.chunk, self.action_dim)
        return torch.tanh(out) if self.tanh else out

    @torch.no_grad()
    def predict(self, frames: np.ndarray) -> np.ndarray:
        """(B, history, d_o) -> (B, chunk, d_a) actions in the simulator's units."""
        x = torch.as_tensor(frames, dtype=torch.float32)
        return self.act_norm.inverse(self(x)).numpy().astype(np.float64)

    def sampler(self, seed: int) -> Callable[[np.ndarray], np.ndarray]:
        """What the executor queries: `predict` itself, which draws nothing (`seed` is unused)."""
        return self.predict

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(B, d_o) -> (B, d_a): one step with no past (the history padded with this frame), the
        chunk's first action. Closed-loop evaluation uses `study.evaluate.control.controller`."""
        return self.predict(np.repeat(obs[:, None], self.history, axis=1))[:, 0]

    def flops_per_sample(self) -> int:
        """Multiply-adds x2 of one forward pass; a training step costs ~3x this."""
        return sum(2 * m.in_features * m.out_features for m in self.net if isinstance(m, nn.Linear))
