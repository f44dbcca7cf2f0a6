"""Training samples of a policy with history and chunking: frame windows in, action chunks out.

Sample t of a demo sees frames t - history + 1 .. t and is trained on actions t .. t + chunk - 1.
Frames before the demo's start repeat its first frame (what the executor does at an episode's
start, `study.evaluate.control`); actions past its end are masked out of the loss, so a truncated
demo teaches nothing about what it never shows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from study.data.demos import Demo


@dataclass
class Windows:
    frames: np.ndarray  # (n, history, d_o)
    targets: np.ndarray  # (n, chunk, d_a); past a demo's end, its last action (masked)
    mask: np.ndarray  # (n, chunk) bool: the target is a real action of the demo

    def __len__(self) -> int:
        return len(self.frames)


def demo_windows(demo: Demo, history: int, chunk: int) -> Windows:
    steps = np.arange(demo.length)
    past = np.clip(steps[:, None] + np.arange(1 - history, 1), 0, None)
    ahead = steps[:, None] + np.arange(chunk)
    mask = ahead < demo.length
    return Windows(demo.observations[past], demo.actions[np.minimum(ahead, demo.length - 1)], mask)


def make_windows(demos: Sequence[Demo], history: int, chunk: int) -> Windows:
    """Every step of every demo, in demo order."""
    if not demos:
        raise ValueError("no training demos: scale.n_train must be >= 1")
    parts = [demo_windows(d, history, chunk) for d in demos]
    return Windows(
        np.concatenate([p.frames for p in parts]),
        np.concatenate([p.targets for p in parts]),
        np.concatenate([p.mask for p in parts]),
    )


def step_arrays(demos: Sequence[Demo]) -> tuple[np.ndarray, np.ndarray]:
    """All observations (n, d_o) and actions (n, d_a): what the normalisers are fitted to."""
    return np.concatenate([d.observations for d in demos]), np.concatenate([d.actions for d in demos])
