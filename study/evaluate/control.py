"""Executing a chunking, history-reading policy closed loop on B episodes at once.

Each step the executor appends the new observation to every episode's frame buffer, queries
the policy for a chunk of actions, and acts with the temporal ensemble of all predictions made
so far for this step (ACT, Zhao et al. 2023): the prediction made i queries after the oldest one
weighs exp(-m * i), so with m > 0 older predictions count more and the action changes smoothly.
With history 1 and chunk 1 this is the plain one-step policy.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from study.learn.policy import MLPPolicy

Predict = Callable[[np.ndarray], np.ndarray]  # (B, history, d_o) -> (B, chunk, d_a)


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

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """(B, d_o) this step's observations -> (B, d_a) the actions to execute."""
        if self._frames is None:  # the episode's first step: its past is this frame, repeated
            self._frames = np.repeat(obs[:, None], self.history, axis=1)
        else:
            self._frames = np.concatenate([self._frames[:, 1:], obs[:, None]], axis=1)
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


def controller(policy: MLPPolicy) -> ChunkExecutor:
    """The executor of a trained `MLPPolicy` (its history, chunk and ensembling decay)."""
    return ChunkExecutor(policy.predict, policy.history, policy.chunk, policy.ensemble_decay)
