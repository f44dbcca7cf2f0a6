"""Closed-loop evaluation of a policy on fresh episodes, all stepped as one batch.

The episodes come from a seed range of their own (`EvalConfig.seed_offset`, the `evaluation`
config section), apart from the stream the job's demos are drawn from, as diffusion_policy's env
runners keep their test seeds apart from the training seeds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from study.checks import require_int
from study.evaluate.outcomes import failure_shares, outcomes
from study.testbed import Testbed

# (B, obs_dim) -> (B, action_dim); a stateful one (`study.evaluate.control.ChunkExecutor`) also has
# `reset(batch)`, which `evaluate` calls before the first step.
Policy = Callable[[np.ndarray], np.ndarray]


@dataclass
class EvalConfig:
    """Where the evaluation episodes come from (conf/config.yaml's `evaluation`)."""

    seed_offset: int = 1_000_003  # episode i of job seed s: stream (s, seed_offset, i)

    def __post_init__(self) -> None:
        require_int("evaluation.seed_offset", self.seed_offset, 0)


@dataclass
class Rollouts:
    states: np.ndarray  # (B, T, state_dim) before each step
    actions: np.ndarray  # (B, T, action_dim) as executed
    success: np.ndarray  # (B,)
    grasped: np.ndarray  # (B, T + 1) the block is held, from the reset state to the final one
    object_height: np.ndarray  # (B, T + 1) the block's centre above the table plane (m)
    rest_height: float  # the block's centre height when it rests on the table

    @property
    def success_rate(self) -> float:
        return float(self.success.mean())

    def outcomes(self) -> np.ndarray:
        """(B,) "success" or the failure mode of each episode (`study.evaluate.outcomes`)."""
        return outcomes(self.success, self.grasped, self.object_height, self.rest_height)

    def failure_shares(self) -> dict[str, float]:
        """Share of all episodes that end in each failure mode."""
        return failure_shares(self.outcomes())

    def head(self, n: int) -> Rollouts:
        """The first n episodes."""
        return Rollouts(
            self.states[:n],
            self.actions[:n],
            self.success[:n],
            self.grasped[:n],
            self.object_height[:n],
            self.rest_height,
        )


def eval_episodes(
    testbed: Testbed, seed: int, n_episodes: int, config: EvalConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Initial conditions (B, k) (the NumPy testbed's block positions, Fetch's reset seeds) and
    perception noise (B, T, 3) of evaluation episode i, each from its own stream: disjoint from
    the demos' and the same whichever batch the episode is run in."""
    if n_episodes < 1:
        raise ValueError(f"n_rollouts={n_episodes} is invalid: must be >= 1")
    starts, noise = [], []
    for i in range(n_episodes):
        rng = np.random.default_rng(np.random.SeedSequence([seed, config.seed_offset, i]))
        starts.append(testbed.sample_starts(rng, 1)[0])
        noise.append(testbed.sample_noise(rng, 1)[0])
    return np.array(starts), np.array(noise)


def evaluate(testbed: Testbed, policy: Policy, starts: np.ndarray, noise: np.ndarray) -> Rollouts:
    """Run `policy` closed loop on all episodes at once."""
    env = testbed.env()
    state = env.reset(starts)
    n, horizon, layout = len(starts), testbed.horizon, testbed.layout
    reset = getattr(policy, "reset", None)
    if reset is not None:
        reset(n)
    states = np.empty((n, horizon, layout.state_dim))
    actions = np.empty((n, horizon, layout.action_dim))
    grasped = np.empty((n, horizon + 1), dtype=bool)
    height = np.empty((n, horizon + 1))
    for t in range(horizon):
        states[:, t] = state.physical()
        grasped[:, t], height[:, t] = state.grasped, state.object_pos[:, 2]
        actions[:, t] = env.clip_action(policy(env.observe(state, noise[:, t])))
        state = env.step(state, actions[:, t])
    grasped[:, horizon], height[:, horizon] = state.grasped, state.object_pos[:, 2]
    return Rollouts(states, actions, env.success(state), grasped, height, testbed.rest_height)
