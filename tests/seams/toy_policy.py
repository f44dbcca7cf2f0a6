"""A policy class from outside the study: behaviour cloning whose inputs are jittered while it trains.

All a policy class needs is this module and `conf/policy/jittered.yaml`, which names it by import path."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import torch

from study.learn.policy import MLPPolicy, PolicyConfig
from study.learn.registry import register_policy

JITTER = 0.05  # sd of the noise added to the normalised inputs


class Jitter:
    """(K, B, in) inputs plus noise from each policy's own stream; the targets unchanged."""

    def __init__(self, seeds: Sequence[int]) -> None:
        self.streams = [torch.Generator().manual_seed(int(s) + 1) for s in seeds]

    def __call__(self, x: torch.Tensor, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        noise = torch.stack([torch.randn(x.shape[1:], generator=g) for g in self.streams])
        return x + JITTER * noise.to(x.dtype), y


@register_policy
class JitteredBC(MLPPolicy):
    objective: ClassVar[str] = "jittered_bc"

    @staticmethod
    def training_pairs(seeds: Sequence[int], config: PolicyConfig) -> Jitter:
        return Jitter(seeds)
