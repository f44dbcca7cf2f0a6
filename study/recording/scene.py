"""The static world of a recording, from its testbed: table, workspace and goal (`scene/...`), and an
episode's own goal where each episode has one (Fetch)."""

from __future__ import annotations

import numpy as np
import rerun as rr

from study.recording.style import GOAL_COLOR, GOAL_MARK
from study.testbed import Layout, Scene


def log_scene(rec: rr.RecordingStream, scene: Scene) -> None:
    """The static world: the table, the workspace box and, where it is fixed, the goal disc."""
    low, high = np.asarray(scene.workspace_low, np.float32), np.asarray(scene.workspace_high, np.float32)
    center, half = (low + high) / 2, (high - low) / 2
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        "scene/table",
        rr.Boxes3D(
            centers=[[center[0], center[1], low[2] - 0.002]],
            half_sizes=[[half[0], half[1], 0.002]],
            colors=[[205, 190, 165, 255]],
            fill_mode="solid",
        ),
        static=True,
    )
    rec.log(
        "scene/workspace",
        rr.Boxes3D(centers=[center], half_sizes=[half], colors=[[120, 120, 120, 90]], radii=0.0005),
        static=True,
    )
    if scene.goal is None:
        return  # each episode has its own goal, logged with its paths
    rec.log(
        "scene/goal",
        rr.Cylinders3D(
            lengths=[0.002],
            radii=[scene.goal_radius],
            centers=[[scene.goal[0], scene.goal[1], scene.goal[2] + 0.001]],
            colors=[GOAL_COLOR],
            fill_mode="solid",
            labels=["goal"],
        ),
        static=True,
    )


def log_goal(rec: rr.RecordingStream, base: str, states: np.ndarray, layout: Layout) -> None:
    """An episode's own goal (a testbed whose goal is part of the state): a sphere of the goal's radius."""
    if layout.goal is None:
        return
    rec.log(
        f"{base}/goal",
        rr.Points3D([states[0, layout.goal]], radii=[GOAL_MARK], colors=[GOAL_COLOR], labels=["goal"]),
        static=True,
    )
