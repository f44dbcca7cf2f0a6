"""Phase-based scripted expert for Fetch pick-and-place, batched, from privileged state.

Hover above the block, descend onto it with the fingers open, close them for a few steps, lift
it, carry it at least `LIFT` above the table to above the goal, lower it onto the goal and hold
it there (the env's goals are on the table or in the air; success is the block at the goal).
A grasp that missed goes back to hovering; a block lost during the carry is not picked up again
(the arm goes on to the goal, as the NumPy testbed's expert does), so a release in the carry
fails as the physics decides. Translation is proportional control in the env's action unit,
clipped to `max_action`.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from study.testbed.fetch.config import FetchConfig
from study.testbed.fetch.env import ACTION_DIM, FetchState

LIFT = 0.08  # the lowest carry height above the block's resting height (m): the block is not dragged


class Phase(IntEnum):
    APPROACH = 0
    DESCEND = 1
    GRASP = 2
    LIFT = 3
    CARRY = 4
    PLACE = 5
    HOLD = 6


class FetchExpert:
    """Stateful batched controller; `reset(batch)` then `act` once per step."""

    def __init__(self, config: FetchConfig, rest_height: float) -> None:
        self.config = config
        self.rest_height = rest_height

    def reset(self, batch: int) -> None:
        self.phase = np.full(batch, Phase.APPROACH, dtype=np.int64)
        self.closing = np.zeros(batch, dtype=np.int64)  # steps spent closing the fingers
        self.carry_start = np.full((batch, 3), np.nan)
        self.carry_end = np.full((batch, 3), np.nan)  # above the goal: where the carry phase ends

    @property
    def carrying(self) -> np.ndarray:
        return self.phase == Phase.CARRY

    def carry_progress(self, state: FetchState) -> np.ndarray:
        total = np.linalg.norm(self.carry_end - self.carry_start, axis=1)
        left = np.linalg.norm(self.carry_end - state.ee_pos, axis=1)
        safe = np.where(np.isfinite(total) & (total > 0), total, 1.0)
        progress = np.clip(1.0 - left / safe, 0.0, 1.0)
        return np.where(self.carrying, progress, 0.0)

    def release_coordinate(self, state: FetchState) -> np.ndarray:
        """The carry's progress: goals differ per episode, so the release point is a share of it."""
        return self.carry_progress(state)

    def _target(self, state: FetchState) -> np.ndarray:
        """(B, 3) where each episode's phase sends the grip site."""
        obj, goal, ee, p = state.object_pos, state.goal, state.ee_pos, self.phase
        carry_z = self.rest_height + LIFT
        hover = obj + np.array([0.0, 0.0, self.config.hover])
        lifted = np.column_stack([ee[:, :2], np.maximum(ee[:, 2], carry_z)])
        targets = [hover, obj, ee, lifted, self._above_goal(state), goal, goal]
        return np.select([p[:, None] == k for k in Phase], targets, default=ee)

    def _above_goal(self, state: FetchState) -> np.ndarray:
        """(B, 3) the goal, raised to the carry height where it is lower."""
        goal = state.goal
        return np.column_stack([goal[:, :2], np.maximum(goal[:, 2], self.rest_height + LIFT)])

    def _advance(self, state: FetchState) -> None:
        reached = np.linalg.norm(self._target(state) - state.ee_pos, axis=1) <= self.config.tolerance
        p = self.phase
        closed = self.closing >= self.config.grasp_steps
        done = np.where(p == Phase.GRASP, closed, reached) & (p < Phase.HOLD)
        new = np.where(done, p + 1, p)
        missed = (p == Phase.GRASP) & closed & ~state.grasped
        new[missed] = Phase.APPROACH
        starting = (new == Phase.CARRY) & (p != Phase.CARRY)
        self.carry_start[starting] = state.ee_pos[starting]
        self.carry_end[starting] = self._above_goal(state)[starting]
        self.closing = np.where(new == Phase.GRASP, self.closing + (p == Phase.GRASP), 0)
        self.phase = new

    def act(self, state: FetchState) -> np.ndarray:
        self._advance(state)
        c = self.config
        action = np.zeros((state.batch, ACTION_DIM))
        limit = np.where(self.carrying, c.carry_action, c.max_action)[:, None]
        action[:, :3] = np.clip(c.gain * (self._target(state) - state.ee_pos), -limit, limit)
        holding = self.phase >= Phase.GRASP
        action[:, 3] = np.where(holding, -1.0, 1.0)
        return action
