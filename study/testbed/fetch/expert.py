"""Phase-based scripted expert for Fetch pick-and-place, batched, from privileged state.

Hover above the block, descend onto it with the fingers open, close them for a few steps, then
carry the block to the goal and hold it there. A grasp that missed goes back to hovering. The
carry first rises to `LIFT` above the table where the goal is low, so the block is not dragged.
Translation is proportional control in the env's action unit, clipped to `max_action`.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from study.testbed.fetch.config import FetchConfig
from study.testbed.fetch.env import ACTION_DIM, FetchState

LIFT = 0.08  # carry height above the block's resting height where the goal is lower (m)
GOAL_NEAR = 0.02  # within this (xy, m) of the goal the carry goes straight to it


class Phase(IntEnum):
    APPROACH = 0
    DESCEND = 1
    GRASP = 2
    CARRY = 3
    HOLD = 4


class FetchExpert:
    """Stateful batched controller; `reset(batch)` then `act` once per step."""

    def __init__(self, config: FetchConfig, rest_height: float) -> None:
        self.config = config
        self.rest_height = rest_height

    def reset(self, batch: int) -> None:
        self.phase = np.full(batch, Phase.APPROACH, dtype=np.int64)
        self.closing = np.zeros(batch, dtype=np.int64)  # steps spent closing the fingers
        self.carry_start = np.full((batch, 3), np.nan)

    @property
    def carrying(self) -> np.ndarray:
        return self.phase == Phase.CARRY

    def carry_progress(self, state: FetchState) -> np.ndarray:
        total = np.linalg.norm(state.goal - self.carry_start, axis=1)
        left = np.linalg.norm(state.goal - state.ee_pos, axis=1)
        safe = np.where(np.isfinite(total) & (total > 0), total, 1.0)
        progress = np.clip(1.0 - left / safe, 0.0, 1.0)
        return np.where(self.carrying, progress, 0.0)

    def release_coordinate(self, state: FetchState) -> np.ndarray:
        """The carry's progress: goals differ per episode, so the release point is a share of it."""
        return self.carry_progress(state)

    def _target(self, state: FetchState) -> np.ndarray:
        """(B, 3) where each episode's phase sends the grip site."""
        obj, goal, p = state.object_pos, state.goal, self.phase
        hover = obj + np.array([0.0, 0.0, self.config.hover])
        far = np.linalg.norm(goal[:, :2] - state.ee_pos[:, :2], axis=1) > GOAL_NEAR
        via = goal.copy()
        via[:, 2] = np.where(far, np.maximum(goal[:, 2], self.rest_height + LIFT), goal[:, 2])
        return np.select(
            [p[:, None] == k for k in Phase], [hover, obj, state.ee_pos, via, goal], default=state.ee_pos
        )

    def _advance(self, state: FetchState) -> None:
        reached = np.linalg.norm(self._target(state) - state.ee_pos, axis=1) <= self.config.tolerance
        p = self.phase
        closed = self.closing >= self.config.grasp_steps
        done = np.where(p == Phase.GRASP, closed, reached) & (p < Phase.HOLD)
        new = np.where(done, p + 1, p)
        missed = (p == Phase.GRASP) & closed & ~state.grasped
        new[missed] = Phase.APPROACH
        lost = (p == Phase.CARRY) & ~state.grasped  # the block slipped: pick it up again
        new[lost] = Phase.APPROACH
        starting = (new == Phase.CARRY) & (p != Phase.CARRY)
        self.carry_start[starting] = state.ee_pos[starting]
        self.closing = np.where(new == Phase.GRASP, self.closing + (p == Phase.GRASP), 0)
        self.phase = new

    def act(self, state: FetchState) -> np.ndarray:
        self._advance(state)
        c = self.config
        action = np.zeros((state.batch, ACTION_DIM))
        action[:, :3] = np.clip(c.gain * (self._target(state) - state.ee_pos), -c.max_action, c.max_action)
        holding = self.phase >= Phase.GRASP
        action[:, 3] = np.where(holding, -1.0, 1.0)
        return action
