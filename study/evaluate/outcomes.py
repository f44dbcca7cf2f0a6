"""How an evaluation episode ends: success, or one of four failure modes.

- `never_grasped`: the block was never held;
- `held_at_end`: the block is still in the fingers when the episode ends;
- `dropped_in_carry`: the fingers last let go of the block in the air (it fell more than
  `DROP_HEIGHT`), away from the goal;
- `released_off_goal`: the fingers last let go of the block at the table (set down from at most
  `DROP_HEIGHT`), outside the goal disc.

The four are exclusive and, with success, cover every episode.
"""

from __future__ import annotations

import numpy as np

SUCCESS = "success"
FAILURE_MODES = ("never_grasped", "dropped_in_carry", "held_at_end", "released_off_goal")
# The expert sets the block down from at most 2 cm (PLACE_Z within its 1 cm tolerance); a carried
# block rides 13 cm above its resting height. 3 cm separates the two with margin both ways.
DROP_HEIGHT = 0.03


def outcomes(
    success: np.ndarray, grasped: np.ndarray, object_height: np.ndarray, rest_height: float
) -> np.ndarray:
    """(B,) outcome names from success (B,), grasp flags (B, T + 1) and block heights (B, T + 1)."""
    success, grasped = np.asarray(success, dtype=bool), np.asarray(grasped, dtype=bool)
    if grasped.shape != np.shape(object_height) or grasped.shape[:1] != success.shape:
        raise ValueError(
            f"outcomes need success (B,), grasped and object_height (B, T + 1); got {success.shape}, "
            f"{grasped.shape} and {np.shape(object_height)}"
        )
    steps = grasped.shape[1]
    # The last state in which the block was held (0 if never: masked out below).
    last_held = steps - 1 - np.argmax(grasped[:, ::-1], axis=1)
    fall = np.take_along_axis(np.asarray(object_height), last_held[:, None], axis=1)[:, 0] - rest_height
    out = np.where(fall > DROP_HEIGHT, "dropped_in_carry", "released_off_goal").astype(object)
    out[grasped[:, -1]] = "held_at_end"
    out[~grasped.any(axis=1)] = "never_grasped"
    out[success] = SUCCESS
    return out


def failure_shares(names: np.ndarray) -> dict[str, float]:
    """Share of all episodes ending in each failure mode (zero for a mode that never occurs)."""
    names = np.asarray(names)
    if len(names) == 0:
        raise ValueError("failure shares of zero episodes are undefined")
    return {mode: float(np.mean(names == mode)) for mode in FAILURE_MODES}
