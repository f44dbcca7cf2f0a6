"""The early-release signature: does a policy open its gripper during the carry?

The paper reads its structural regime as averaging: behaviour cloning averages the
early-release demos' open command with the clean demos' closed one, so the mean
command sags but need not cross the release threshold. A generative policy may
instead sample the open command as a mode. Two measures of evaluation rollouts tell
the two apart, computed from what was executed, not from the policy class:

- the **release signature** of an episode: while its block was carried (held, lifted
  more than `DROP_HEIGHT` above its resting height, outside the goal disc), the
  executed gripper command fell below the release threshold, the closure under which
  the fingers let go (`SimConfig.contact_closure`; a binary gripper's executed command
  is 0 or 1, so the same threshold holds);
- the **carry command**: the mean executed gripper command over the carry steps of an
  episode, averaged over the episodes that carried, the averaged command of a BC policy.

The carry test shares `DROP_HEIGHT` with the failure modes (`study.evaluate.outcomes`):
a block set down by the expert is never "lifted", so a clean place-and-release at the
goal is no signature, nor is letting go above the goal disc.
"""

from __future__ import annotations

import numpy as np

from study.evaluate.outcomes import DROP_HEIGHT
from study.evaluate.rollouts import Rollouts
from study.sim.env import GRIPPER_TARGET, OBJECT_POSITION, SimConfig


def carrying(
    grasped: np.ndarray,
    object_height: np.ndarray,
    rest_height: float,
    block_xy: np.ndarray,
    goal: tuple[float, float],
    goal_radius: float,
) -> np.ndarray:
    """(B, T) bool: before step t the block is held, lifted above DROP_HEIGHT and outside the goal disc.

    grasped and object_height are (B, T) (the states before each step), block_xy (B, T, 2)."""
    lifted = np.asarray(object_height) - rest_height > DROP_HEIGHT
    away = np.linalg.norm(np.asarray(block_xy) - np.asarray(goal), axis=-1) > goal_radius
    return np.asarray(grasped, dtype=bool) & lifted & away


def _carry_and_command(rollouts: Rollouts, sim: SimConfig) -> tuple[np.ndarray, np.ndarray]:
    steps = rollouts.actions.shape[1]
    carry = carrying(
        rollouts.grasped[:, :steps],
        rollouts.object_height[:, :steps],
        rollouts.rest_height,
        rollouts.states[:, :, OBJECT_POSITION][..., :2],
        sim.goal,
        sim.goal_radius,
    )
    return carry, rollouts.actions[:, :, GRIPPER_TARGET]


def release_signature(rollouts: Rollouts, sim: SimConfig) -> np.ndarray:
    """(B,) bool: the episode commanded the fingers open while carrying its block."""
    carry, command = _carry_and_command(rollouts, sim)
    return (carry & (command < sim.contact_closure)).any(axis=1)


def carry_command(rollouts: Rollouts, sim: SimConfig) -> float | None:
    """Mean over the episodes that carried of each one's mean gripper command while carrying; None if
    no episode carried its block."""
    carry, command = _carry_and_command(rollouts, sim)
    carried = carry.any(axis=1)
    if not carried.any():
        return None
    per_episode = (command * carry).sum(axis=1)[carried] / carry.sum(axis=1)[carried]
    return float(per_episode.mean())


# The keys on a testbed the measure is not defined for yet: its carry test and release threshold are
# the NumPy gripper's (fixed goal disc, closure command in [0, 1]); Fetch's goals move and +1 opens.
UNMEASURED: dict[str, float | None] = {"release_signature_share": None, "carry_gripper_command": None}


def mechanism_fields(rollouts: Rollouts, sim: SimConfig) -> dict[str, float | None]:
    """The `result.json` keys of the measure: the share of all episodes with the signature, and the
    carry command."""
    return {
        "release_signature_share": float(release_signature(rollouts, sim).mean()),
        "carry_gripper_command": carry_command(rollouts, sim),
    }
