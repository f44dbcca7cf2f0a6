"""Closed-loop evaluation of a policy on fresh episodes, all stepped as one batch."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from study.sim.env import ACTION_DIM, STATE_DIM, PickPlaceEnv

# Evaluation episodes draw their initial states from seeds offset by this much
# from the job seed's demo stream, so no evaluation episode replays a demo.
EVAL_SEED_OFFSET = 1_000_003

Policy = Callable[[np.ndarray], np.ndarray]  # (B, OBS_DIM) -> (B, ACTION_DIM)


@dataclass
class Rollouts:
    states: np.ndarray  # (B, T, STATE_DIM)
    actions: np.ndarray  # (B, T, ACTION_DIM)
    success: np.ndarray  # (B,)

    @property
    def success_rate(self) -> float:
        return float(self.success.mean())


def eval_episodes(env: PickPlaceEnv, seed: int, n_episodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Initial block positions (B, 2) and perception noise (B, T, 3) of evaluation
    episode i, each from its own stream: disjoint from the demos' and the same
    whichever batch the episode is run in."""
    if n_episodes < 1:
        raise ValueError(f"n_rollouts={n_episodes} is invalid: must be >= 1")
    xy, noise = [], []
    for i in range(n_episodes):
        rng = np.random.default_rng(np.random.SeedSequence([seed, EVAL_SEED_OFFSET, i]))
        xy.append(env.sample_objects(rng, 1)[0])
        noise.append(env.sample_noise(rng, 1)[0])
    return np.array(xy), np.array(noise)


def evaluate(env: PickPlaceEnv, policy: Policy, object_xy: np.ndarray, noise: np.ndarray) -> Rollouts:
    """Run `policy` closed loop on all episodes at once."""
    state = env.reset(object_xy)
    n, horizon = len(object_xy), env.config.horizon
    states = np.empty((n, horizon, STATE_DIM))
    actions = np.empty((n, horizon, ACTION_DIM))
    for t in range(horizon):
        states[:, t] = state.physical()
        actions[:, t] = env.clip_action(policy(env.observe(state, noise[:, t])))
        state = env.step(state, actions[:, t])
    return Rollouts(states, actions, env.success(state))
