"""Where a recorded demo stops: at the horizon, or just after its task's success test first passes.

Real recordings end when the operator has placed the block, so a demo that fails (drops it, never
places it) runs longer than a clean one: the length confound the follow-up study found on LIBERO
(arXiv 2606.10229). `testbed.episode_end=success` records demos that way on either testbed;
policy evaluation always runs the full horizon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from study.checks import require

EPISODE_ENDS = ("horizon", "success")


@dataclass(frozen=True)
class EpisodeEnd:
    """Where a recorded demo stops: at the horizon, or `margin` steps after the task's success test
    first passes (as a teleoperator stops recording once the block is down). A demo that never
    succeeds runs to the horizon either way."""

    mode: str = "horizon"
    margin: int = 5

    def __post_init__(self) -> None:
        require(self.mode in EPISODE_ENDS, "testbed.episode_end", self.mode, " | ".join(EPISODE_ENDS))
        require(
            isinstance(self.margin, int) and not isinstance(self.margin, bool) and self.margin >= 0,
            "testbed.end_margin",
            self.margin,
            "integers >= 0",
        )

    def lengths(self, first_success: np.ndarray, horizon: int) -> np.ndarray:
        """(B,) each demo's recorded length from the state its success test first passed at (-1: never;
        `record_entries`)."""
        if self.mode == "horizon":
            return np.full(len(first_success), horizon)
        ends = np.where(first_success >= 0, first_success + self.margin + 1, horizon)
        return np.minimum(ends, horizon)

    def key(self) -> dict[str, object]:
        """Its part of a pool's cache key: nothing at the default, so horizon pools keep their keys."""
        # `success`: counted as an entry into success (`record_entries`), a rule a cached pool must share
        ended = {"mode": self.mode, "margin": self.margin, "success": "entry"}
        return {} if self == EpisodeEnd() else {"episode_end": ended}


def record_entries(first: np.ndarray, now: np.ndarray, before: np.ndarray, t: int) -> None:
    """Mark, in place, the episodes whose success test passes at state `t` for the first time after
    failing at `t - 1`: the task done, not a block that started inside the goal (Fetch samples such
    goals), whose demo would otherwise end at once."""
    first[(first < 0) & now & ~before & (t > 0)] = t
