"""Phase-based scripted expert with privileged state, batched.

Each environment walks through the phases below; a phase ends when its
target is reached (or, for the gripper phases, after the fingers have moved).
Translation is proportional control with the simulator's speed limit, so the
speed profile of each reach is a smooth rise and fall.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from study.sim.env import ACTION_DIM, SimConfig, SimState, finger_stop


class Phase(IntEnum):
    APPROACH = 0
    DESCEND = 1
    GRASP = 2
    LIFT = 3
    CARRY = 4
    PLACE = 5
    RELEASE = 6
    RETREAT = 7


HOVER_Z = 0.12  # approach height above the table (m)
CARRY_Z = 0.15  # carry height, clears the block's own height with margin (m)
PLACE_Z = 0.03  # fingers just above the table when letting go (m)
GAIN = 0.35  # proportional gain per step: reaches settle in ~10 steps
TOLERANCE = 0.01  # a reach is done within 1 cm of its target (m)


class ScriptedExpert:
    """Stateful batched controller; call `reset` then `act` once per step."""

    def __init__(self, config: SimConfig) -> None:
        self.config = config
        self._goal = np.asarray(config.goal, dtype=float)

    def reset(self, batch: int) -> None:
        self.phase = np.full(batch, Phase.APPROACH, dtype=np.int64)
        self.carry_start = np.full((batch, 2), np.nan)

    @property
    def carrying(self) -> np.ndarray:
        """(B,) bool: in the carry phase."""
        return self.phase == Phase.CARRY

    def release_coordinate(self, state: SimState) -> np.ndarray:
        """(B,) the arm's x: the early release fires at a fixed place in the workspace."""
        return state.ee_pos[:, 0]

    def carry_progress(self, state: SimState) -> np.ndarray:
        """(B,) fraction of the carry distance covered; 0 outside the carry."""
        total = np.linalg.norm(self._goal - self.carry_start, axis=1)
        left = np.linalg.norm(self._goal - state.ee_pos[:, :2], axis=1)
        progress = np.where(total > 0, 1.0 - left / np.where(total > 0, total, 1.0), 0.0)
        return np.where(self.phase == Phase.CARRY, np.clip(progress, 0.0, 1.0), 0.0)

    def _targets(self, state: SimState) -> tuple[np.ndarray, np.ndarray]:
        """Position target (B, 3) and gripper target (B,) for each env's phase."""
        obj, goal, p = state.object_pos, self._goal, self.phase
        above_obj = np.column_stack([obj[:, :2], np.full(len(p), HOVER_Z)])
        above_goal = np.column_stack([np.tile(goal, (len(p), 1)), np.full(len(p), CARRY_Z)])
        at_goal = np.column_stack([np.tile(goal, (len(p), 1)), np.full(len(p), PLACE_Z)])
        lifted = np.column_stack([state.ee_pos[:, :2], np.full(len(p), CARRY_Z)])
        home = np.tile(np.asarray(self.config.home, dtype=float), (len(p), 1))
        position = np.select(
            [p[:, None] == k for k in Phase],
            [above_obj, obj, state.ee_pos, lifted, above_goal, at_goal, state.ee_pos, home],
        )
        closed = (p >= Phase.GRASP) & (p <= Phase.PLACE)
        return position, closed.astype(float)

    def _advance(self, state: SimState, position: np.ndarray) -> None:
        reached = np.linalg.norm(position - state.ee_pos, axis=1) <= TOLERANCE
        p = self.phase
        done = np.select(
            [p == Phase.GRASP, p == Phase.RELEASE, p == Phase.RETREAT],
            # a grasp is done once the fingers stop: fully closed, or on the block (rigid fingers)
            [
                state.gripper >= finger_stop(self.config, state.grasped),
                state.gripper <= 0.0,
                np.zeros_like(reached),
            ],
            default=reached,
        )
        # A grasp that missed the block goes back to hovering above it.
        missed = (p == Phase.GRASP) & done & ~state.grasped
        new_phase = np.where(done, p + 1, p)
        new_phase[missed] = Phase.APPROACH
        starting_carry = (new_phase == Phase.CARRY) & (p != Phase.CARRY)
        self.carry_start[starting_carry] = state.ee_pos[starting_carry, :2]
        self.phase = new_phase

    def act(self, state: SimState) -> np.ndarray:
        """(B, ACTION_DIM) action for the current state; advances phases first."""
        position, _ = self._targets(state)
        self._advance(state, position)
        position, gripper = self._targets(state)
        action = np.zeros((state.batch, ACTION_DIM))
        limit = self.config.max_translation
        action[:, :3] = np.clip(GAIN * (position - state.ee_pos), -limit, limit)
        action[:, 3:6] = self._rotation(state)
        action[:, 6] = gripper
        return action

    def _rotation(self, state: SimState) -> np.ndarray:
        """Turn the wrist's yaw toward the goal while carrying, level otherwise."""
        to_goal = self._goal - np.nan_to_num(self.carry_start)
        heading = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        carrying = (self.phase >= Phase.CARRY) & (self.phase <= Phase.PLACE)
        target = np.zeros_like(state.ee_rot)
        target[:, 2] = np.where(carrying, heading, 0.0)
        limit = self.config.max_rotation
        return np.clip(GAIN * (target - state.ee_rot), -limit, limit)
