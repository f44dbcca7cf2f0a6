"""Behaviour-cloning training: masked MSE on normalised action chunks, AdamW, warm-up + cosine.

Optional, each from `PolicyConfig`: an exponential moving average of the weights (the EMA is the
policy), and a held-out share of the training demos whose loss picks the checkpoint (a measured
training length). Deterministic for a seed on CPU.

This module holds the loop's parts (schedules, batches, the held-out split); the loop itself is the
stacked one (`study.learn.batched`), which trains several policies that share a learner as one
model; `batched.train_policy` is that loop with a single policy, so a policy trained alone and the
same policy trained beside others give the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from study.data.demos import Demo
from study.learn.factory import Policy
from study.learn.policy import PolicyConfig

HOLDOUT_SEED_TAG = 4_243  # the held-out split's stream, apart from the batches' and the init's


@dataclass
class TrainResult:
    policy: Policy  # MLPPolicy or FlowPolicy (study.learn.factory)
    losses: np.ndarray  # (steps,) training loss per step
    seconds: float  # trained in a stack of K: this policy's share, 1/K of the stack's time
    samples: int
    selected_step: int  # the step whose weights are the policy (config.steps without a held-out split)
    val_losses: np.ndarray = field(default_factory=lambda: np.zeros(0))  # held-out loss per evaluation
    group_size: int = 1  # how many policies were trained in the same stack


def split_holdout(demos: Sequence[Demo], share: float, seed: int) -> tuple[list[Demo], list[Demo]]:
    """(training, held-out) demos; the held-out set is round(share * n) demos (at least 1 if share > 0)."""
    if share <= 0:
        return list(demos), []
    n_val = max(1, int(round(share * len(demos))))
    if n_val >= len(demos):
        raise ValueError(f"policy.holdout={share} leaves no training demo of {len(demos)}; lower it")
    rng = np.random.default_rng(np.random.SeedSequence([seed, HOLDOUT_SEED_TAG]))
    held = set(rng.choice(len(demos), size=n_val, replace=False).tolist())
    return [d for i, d in enumerate(demos) if i not in held], [d for i, d in enumerate(demos) if i in held]


def epoch_batches(n: int, batch_size: int, generator: torch.Generator) -> Iterator[torch.Tensor]:
    """Index batches that visit every sample once per epoch, reshuffled each epoch."""
    batch_size = min(batch_size, n)
    while True:
        order = torch.randperm(n, generator=generator)
        yield from order[: n - n % batch_size].view(-1, batch_size)


def ema_decay_at(config: PolicyConfig, step: int) -> float:
    """The EMA's decay after step `step`, with the usual warm-up: min(d, (1 + k) / (10 + k))."""
    return min(config.ema_decay, (1 + step) / (10 + step))


def warmup_cosine(config: PolicyConfig) -> Callable[[int], float]:
    def factor(step: int) -> float:
        if step < config.warmup_steps:
            return (step + 1) / config.warmup_steps
        done = (step - config.warmup_steps) / max(1, config.steps - config.warmup_steps)
        return 0.5 * (1 + math.cos(math.pi * min(done, 1.0)))

    return factor
