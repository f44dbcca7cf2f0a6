"""The early-release signature: does a policy open its gripper during the carry?

The paper reads its structural regime as averaging: behaviour cloning averages the
early-release demos' open command with the clean demos' closed one, so the mean
command sags but need not cross the release threshold. A generative policy may
instead sample the open command as a mode. Two measures of evaluation rollouts tell
the two apart, computed from what was executed, not from the policy class:

- the **release signature** of an episode: while its block was carried (held, lifted
  more than `DROP_HEIGHT` above its resting height, outside the goal disc), the
  executed gripper command fell below the release threshold, the closure under which
  the fingers let go (the testbed's `release_threshold`);
- the **carry command**: the mean executed gripper command over the carry steps of an
  episode, averaged over the episodes that carried, the averaged command of a BC policy;
- the **release-region command**: the same mean over only the carry steps whose arm x lies in
  the band where the early-release demos open (`defects.release_x` +- `release_jitter`). A
  release late in the carry barely moves the whole carry's mean; averaging shows, if anywhere,
  where the releasing and the clean demos disagree.

The carry test shares `DROP_HEIGHT` with the failure modes (`study.evaluate.outcomes`):
a block set down by the expert is never "lifted", so a clean place-and-release at the
goal is no signature, nor is letting go above the goal disc. A testbed whose goal moves
per episode declares no release threshold, and the three keys are null in its results.
"""

from __future__ import annotations

import numpy as np

from study.data.defects import DefectParams
from study.evaluate.outcomes import DROP_HEIGHT
from study.evaluate.rollouts import Rollouts
from study.testbed import Testbed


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


def _carry_and_command(rollouts: Rollouts, testbed: Testbed) -> tuple[np.ndarray, np.ndarray]:
    steps, layout, scene = rollouts.actions.shape[1], testbed.layout, testbed.scene()
    if scene.goal is None:
        raise ValueError(f"the {testbed.name} testbed has no fixed goal disc: the carry test is undefined")
    carry = carrying(
        rollouts.grasped[:, :steps],
        rollouts.object_height[:, :steps],
        rollouts.rest_height,
        rollouts.states[:, :, layout.object_position][..., :2],
        scene.goal[:2],
        scene.goal_radius,
    )
    return carry, rollouts.actions[:, :, layout.gripper_target]


def release_signature(rollouts: Rollouts, testbed: Testbed) -> np.ndarray:
    """(B,) bool: the episode commanded the fingers open while carrying its block."""
    carry, command = _carry_and_command(rollouts, testbed)
    return (carry & (command < testbed.release_threshold)).any(axis=1)


def _mean_command(command: np.ndarray, steps: np.ndarray) -> float | None:
    """Mean over the episodes with any of `steps` of each one's mean command over them; None if none has."""
    counted = steps.any(axis=1)
    if not counted.any():
        return None
    per_episode = (command * steps).sum(axis=1)[counted] / steps.sum(axis=1)[counted]
    return float(per_episode.mean())


def carry_command(rollouts: Rollouts, testbed: Testbed) -> float | None:
    """Mean over the episodes that carried of each one's mean gripper command while carrying; None if
    no episode carried its block."""
    return _mean_command(*reversed(_carry_and_command(rollouts, testbed)))


def release_region_command(rollouts: Rollouts, testbed: Testbed, defects: DefectParams) -> float | None:
    """The carry command over only the carry steps whose arm x lies in the early-release band,
    `defects.release_x` +- `defects.release_jitter`; None if no episode carried through it."""
    carry, command = _carry_and_command(rollouts, testbed)
    x = rollouts.states[:, : carry.shape[1], testbed.layout.ee_position][..., 0]
    band = np.abs(x - defects.release_x) <= defects.release_jitter
    return _mean_command(command, carry & band)


# The keys on a testbed that declares no release threshold.
UNMEASURED: dict[str, float | None] = {
    "release_signature_share": None,
    "carry_gripper_command": None,
    "release_region_command": None,
}


def mechanism_fields(rollouts: Rollouts, testbed: Testbed, defects: DefectParams) -> dict[str, float | None]:
    """The `result.json` keys of the measure: the share of all episodes with the signature, the carry
    command and the release-region command (all null where the testbed declares no threshold)."""
    if testbed.release_threshold is None:
        return dict(UNMEASURED)
    return {
        "release_signature_share": float(release_signature(rollouts, testbed).mean()),
        "carry_gripper_command": carry_command(rollouts, testbed),
        "release_region_command": release_region_command(rollouts, testbed, defects),
    }
