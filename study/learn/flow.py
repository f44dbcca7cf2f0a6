"""A generative action-chunk policy: conditional flow matching with an MLP denoiser.

The formulation is conditional flow matching on the straight (optimal-transport) path
(Lipman et al. 2023, "Flow Matching for Generative Modeling"; the same path is rectified
flow, Liu et al. 2023), used as an action head as Diffusion Policy uses DDPM (Chi et al.
2023). With a normalised action chunk x1, noise x0 ~ N(0, I) and a time t ~ U[0, 1],
the network sees x_t = (1 - t) x0 + t x1 beside the observation and t, and is trained by
(masked) MSE to output either the path's velocity x1 - x0 (`flow_target=velocity`, Lipman
et al.'s form) or the clean chunk x1 (`sample`, as Diffusion Policy's sample prediction and
Li & He 2025's x-prediction): the marginal velocity is then (E[x1 | x_t] - x_t) / (1 - t),
the same flow under a (1 - t)^2 loss weight, and at t = 0 the network starts as the BC
regression. At inference an Euler integration of the velocity field from fresh noise
(t = 0) to t = 1 gives one sample of the chunk: the policy draws a mode of its
demonstrations, where regression averages them.

The denoiser is the paper's MLP (Linear-ReLU-Linear-ReLU-Linear) on [observation frames,
noisy chunk, sinusoidal time features], so the stacked trainer (`study.learn.batched`)
trains it as it trains the BC MLP. Every draw derives from the job's seed: the training
noise and times from (seed, NOISE_SEED_TAG), a held-out split's fixed pairs from
(seed, HELD_OUT_SEED_TAG), and the sampling noise of row i of an evaluation batch from
(seed, SAMPLING_SEED_TAG, i): the protocol's first n_rollouts episodes, the head of the large
evaluation, sample as they would alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np
import torch
from torch import nn

from study.learn.policy import FLOW, Normalizer, PolicyConfig
from study.learn.registry import register_policy

NOISE_SEED_TAG = 6_151  # the training noise and times, apart from the batches' and the init's streams
HELD_OUT_SEED_TAG = 6_173  # one fixed draw of pairs for the held-out loss, so it compares checkpoints
SAMPLING_SEED_TAG = 8_087  # the noise an evaluation episode's chunks start from
VELOCITY = "velocity"  # PolicyConfig.flow_target: the network's output is the velocity itself
MAX_FREQUENCY = 100.0  # rad per unit time: the finest time feature resolves ~1% of the path


def generator(seed: int, *tags: int) -> torch.Generator:
    """A torch generator on the stream (seed, *tags), apart from `torch.manual_seed(seed)`'s."""
    state = np.random.SeedSequence([seed, *tags]).generate_state(1, dtype=np.uint64)[0]
    return torch.Generator().manual_seed(int(state))


def time_features(t: torch.Tensor, n: int) -> torch.Tensor:
    """(B,) flow times in [0, 1] -> (B, n): sin and cos at n / 2 geometric frequencies, 1..100 rad."""
    angles = t[:, None] * torch.logspace(0.0, float(np.log10(MAX_FREQUENCY)), n // 2)
    return torch.cat([angles.sin(), angles.cos()], dim=-1)


def flow_inputs(obs: torch.Tensor, x: torch.Tensor, t: torch.Tensor, n_features: int) -> torch.Tensor:
    """The denoiser's input: (B, history * d_o) normalised frames, (B, chunk, d_a) noisy chunk, (B,) time,
    in the frames' dtype (bf16 in mixed-precision training)."""
    parts = [x.flatten(1), time_features(t, n_features)]
    return torch.cat([obs, *(p.to(obs.dtype) for p in parts)], dim=-1)


def training_pair(
    obs: torch.Tensor, chunk: torch.Tensor, noise_stream: torch.Generator, n_features: int, target: str
) -> tuple[torch.Tensor, torch.Tensor]:
    """One policy's batch: the input at a random point of the path from noise to each chunk, and the
    regression target there: the path's velocity, or (`sample`) the chunk itself."""
    noise = torch.randn(chunk.shape, generator=noise_stream)
    t = torch.rand(chunk.shape[0], generator=noise_stream)
    x_t = noise + t[:, None, None] * (chunk - noise)
    return flow_inputs(obs, x_t, t, n_features), chunk - noise if target == VELOCITY else chunk


class TrainingPairs:
    """The K policies of a stack: each batch's (inputs, velocity targets), each policy's pair drawn from
    its own stream and computed on its own slice, so a policy's numbers do not depend on its stack."""

    def __init__(self, seeds: Sequence[int], n_features: int, target: str) -> None:
        self.streams = [generator(seed, NOISE_SEED_TAG) for seed in seeds]
        self.n_features, self.target = n_features, target

    def __call__(self, x: torch.Tensor, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(K, B, history * d_o) frames, (K, B, chunk, d_a) chunks -> (K, B, in) inputs and their targets."""
        pairs = [
            training_pair(x[i], y[i], s, self.n_features, self.target) for i, s in enumerate(self.streams)
        ]
        return torch.stack([p[0] for p in pairs]), torch.stack([p[1] for p in pairs])


def held_out_pairs(
    x: torch.Tensor, y: torch.Tensor, seed: int, n_features: int, target: str
) -> tuple[torch.Tensor, torch.Tensor]:
    """A fixed draw of pairs on a held-out split: the held-out loss is then a function of the weights."""
    return training_pair(x, y, generator(seed, HELD_OUT_SEED_TAG), n_features, target)


@register_policy
class FlowPolicy(nn.Module):
    """frames -> (velocity field of) an action chunk; built from the single-step training arrays as
    `MLPPolicy`, with the same normalisers (standard: unit-variance actions meet N(0, I) noise).
    It trains on noisy chunks and their flow targets, drawn from each policy's own noise stream."""

    objective: ClassVar[str] = FLOW
    bounded: ClassVar[bool] = False  # a velocity is unbounded

    @staticmethod
    def training_pairs(seeds: Sequence[int], config: PolicyConfig) -> TrainingPairs:
        return TrainingPairs(seeds, config.time_features, config.flow_target)

    @staticmethod
    def held_out_pairs(
        x: torch.Tensor, y: torch.Tensor, seed: int, config: PolicyConfig
    ) -> tuple[torch.Tensor, torch.Tensor]:
        return held_out_pairs(x, y, seed, config.time_features, config.flow_target)

    def __init__(self, obs: np.ndarray, actions: np.ndarray, config: PolicyConfig) -> None:
        super().__init__()
        self.history, self.chunk, self.action_steps = config.history, config.chunk, config.action_steps
        self.ensemble_decay = config.ensemble_decay  # used only if executed with temporal ensembling
        self.denoise_steps, self.n_features = config.denoise_steps, config.time_features
        self.target = config.flow_target
        self.obs_dim, self.action_dim = obs.shape[1], actions.shape[1]
        self.obs_norm = Normalizer(obs, config.std_floor)
        self.act_norm = Normalizer(actions, config.std_floor)
        h = config.hidden
        width = self.history * self.obs_dim + self.chunk * self.action_dim + self.n_features
        self.net = nn.Sequential(
            nn.Linear(width, h),
            nn.ReLU(),
            nn.Linear(h, h),
            nn.ReLU(),
            nn.Linear(h, self.chunk * self.action_dim),
        )

    def velocity(self, obs: torch.Tensor, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """(B, history * d_o) normalised frames, (B, chunk, d_a) point, (B,) time < 1 -> (B, chunk, d_a).

        A `sample` network predicts the chunk's expectation E[x1 | x_t]; the marginal velocity is then
        (E[x1 | x_t] - x_t) / (1 - t), the straight path's."""
        out = self.net(flow_inputs(obs, x, t, self.n_features)).view(-1, self.chunk, self.action_dim)
        return out if self.target == VELOCITY else (out - x) / (1 - t)[:, None, None]

    @torch.no_grad()
    def sample(self, frames: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """(B, history, d_o) frames and (B, chunk, d_a) N(0, I) noise -> (B, chunk, d_a) actions in the
        simulator's units: `denoise_steps` Euler steps of the learned flow from t = 0 to 1."""
        obs = self.obs_norm(torch.as_tensor(frames, dtype=torch.float32)).flatten(1)
        x = torch.as_tensor(noise, dtype=torch.float32)
        dt = 1.0 / self.denoise_steps
        for i in range(self.denoise_steps):
            x = x + dt * self.velocity(obs, x, torch.full((len(x),), i * dt))
        return self.act_norm.inverse(x).numpy().astype(np.float64)

    def sampler(self, seed: int) -> EpisodeSampler:
        """What the executor queries: `sample` with each episode's noise from the job seed's stream."""
        return EpisodeSampler(self, seed)

    def flops_per_sample(self) -> int:
        """Multiply-adds x2 of one pass of the denoiser; a training step costs ~3x this, a query
        `denoise_steps` x this."""
        return sum(2 * m.in_features * m.out_features for m in self.net if isinstance(m, nn.Linear))


class EpisodeSampler:
    """(B, history, d_o) -> (B, chunk, d_a) samples; `reset(batch)` starts row i's noise stream at
    (seed, SAMPLING_SEED_TAG, i), so an episode's samples do not depend on the rows after it."""

    def __init__(self, policy: FlowPolicy, seed: int) -> None:
        self.policy, self.seed = policy, seed
        self._streams: list[np.random.Generator] = []

    def reset(self, batch: int) -> None:
        self._streams = [
            np.random.default_rng(np.random.SeedSequence([self.seed, SAMPLING_SEED_TAG, i]))
            for i in range(batch)
        ]

    def __call__(self, frames: np.ndarray) -> np.ndarray:
        if len(self._streams) != len(frames):
            raise ValueError(
                f"the sampler was reset for {len(self._streams)} episodes and queried for {len(frames)}: "
                "call reset(batch) at the episodes' start"
            )
        shape = (self.policy.chunk, self.policy.action_dim)
        noise = np.stack([stream.standard_normal(shape) for stream in self._streams])
        return self.policy.sample(frames, noise)
