"""Executing a chunking, history-reading policy closed loop on B episodes at once.

Each step the executor appends the new observation to every episode's frame buffer, queries
the policy for a chunk of actions, and acts with the temporal ensemble of all predictions made
so far for this step (ACT, Zhao et al. 2023): the prediction made i queries after the oldest one
weighs exp(-m * i), so with m > 0 older predictions count more and the action changes smoothly.
With history 1 and chunk 1 this is the plain one-step policy.

A policy with `action_steps` n > 0 runs instead with a receding horizon (Diffusion Policy,
Chi et al. 2023): it is queried every n steps and its chunk's first n actions run open loop.
A sampling policy needs this: temporal ensembling would average independent samples of
overlapping chunks, the averaging a generative policy is there not to do.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from study.learn.factory import Policy

Predict = Callable[[np.ndarray], np.ndarray]  # (B, history, d_o) -> (B, chunk, d_a); may have reset(batch)


def push_frame(frames: np.ndarray | None, obs: np.ndarray, history: int) -> np.ndarray:
    """The frame buffer (B, history, d_o) after this step's observations (B, d_o): at an episode's
    first step (no buffer yet) its past is this frame, repeated."""
    if frames is None:
        return np.repeat(obs[:, None], history, axis=1)
    return np.concatenate([frames[:, 1:], obs[:, None]], axis=1)


def reset_predict(predict: Predict, batch: int) -> None:
    """A sampling `predict` starts each episode's noise stream afresh (`study.learn.flow.EpisodeSampler`)."""
    reset = getattr(predict, "reset", None)
    if reset is not None:
        reset(batch)


class ChunkExecutor:
    """Stateful and batched: `reset(batch)` at an episode's start, then call once per step."""

    def __init__(self, predict: Predict, history: int, chunk: int, decay: float) -> None:
        self.predict, self.history, self.chunk, self.decay = predict, history, chunk, decay
        self._frames: np.ndarray | None = None
        self._sums = np.zeros((0, chunk, 0))
        self._weights = np.zeros((0, chunk))

    def reset(self, batch: int) -> None:
        self._frames = None
        self._sums = np.zeros((batch, self.chunk, 0))
        self._weights = np.zeros((batch, self.chunk))
        reset_predict(self.predict, batch)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """(B, d_o) this step's observations -> (B, d_a) the actions to execute."""
        self._frames = push_frame(self._frames, obs, self.history)
        chunk = self.predict(self._frames)
        if self._sums.shape[2] == 0:
            self._sums = np.zeros(chunk.shape)
        # Weights relative to the newest query (weight 1): each older one gains a factor exp(m).
        growth = np.exp(self.decay)
        self._sums = self._sums * growth + chunk
        self._weights = self._weights * growth + 1.0
        action = self._sums[:, 0] / self._weights[:, :1]
        # Step on: slot k now holds the predictions for k steps ahead.
        self._sums = np.concatenate([self._sums[:, 1:], np.zeros_like(self._sums[:, :1])], axis=1)
        self._weights = np.concatenate([self._weights[:, 1:], np.zeros_like(self._weights[:, :1])], axis=1)
        return action


class RecedingExecutor:
    """Stateful and batched: every `action_steps` steps one query, whose first `action_steps` actions
    are executed in turn, open loop."""

    def __init__(self, predict: Predict, history: int, action_steps: int) -> None:
        self.predict, self.history, self.action_steps = predict, history, action_steps
        self._frames: np.ndarray | None = None
        self._plan = np.zeros((0, 0, 0))
        self._next = action_steps

    def reset(self, batch: int) -> None:
        self._frames, self._next = None, self.action_steps
        reset_predict(self.predict, batch)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """(B, d_o) this step's observations -> (B, d_a) the actions to execute."""
        self._frames = push_frame(self._frames, obs, self.history)
        if self._next == self.action_steps:
            self._plan, self._next = self.predict(self._frames), 0
        self._next += 1
        return self._plan[:, self._next - 1]


def controller(policy: Policy, seed: int = 0) -> ChunkExecutor | RecedingExecutor:
    """The executor of a trained policy (its history, chunk, and ensembling decay or action steps);
    a sampling policy draws its noise from the job `seed`'s streams (a regression MLP draws none)."""
    predict = policy.sampler(seed)
    if policy.action_steps:
        return RecedingExecutor(predict, policy.history, policy.action_steps)
    return ChunkExecutor(predict, policy.history, policy.chunk, policy.ensemble_decay)
