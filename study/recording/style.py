"""Colours, sizes and the 3-D eye shared by the recording's entities and its blueprint."""

from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb

from study.testbed import Scene

APP_PREFIX = "demo-audit"
ACTION_COLORS = [
    [230, 80, 80],
    [80, 200, 80],
    [80, 120, 240],
    [240, 170, 60],
    [170, 90, 220],
    [60, 200, 200],
    [40, 40, 40],
]

# Curation colours: trained (kept and sampled), kept but not sampled, dropped.
TRAINED = np.array([30, 190, 80, 255], dtype=np.uint8)
KEPT = np.array([150, 215, 165, 200], dtype=np.uint8)
DROPPED = np.array([200, 95, 95, 150], dtype=np.uint8)
DEFECT = np.array([255, 150, 0, 255], dtype=np.uint8)
SUCCESS = np.array([40, 200, 90, 255], dtype=np.uint8)
FAILURE = np.array([230, 50, 50, 255], dtype=np.uint8)

EE_RADIUS = 0.0009
OBJECT_RADIUS = 0.0006
MARK_RADIUS = 0.0045  # defect onset
DOT_RADIUS = 0.0018  # affected steps after the onset
MAX_DOTS = 25
TABLE_COLUMNS = ["demo_id", "score", "kept", "trained", "label"]
GOAL_COLOR = [60, 130, 230, 255]
GOAL_MARK = 0.008  # radius of an episode's own goal point (m)


def eye_controls(scene: Scene) -> rrb.EyeControls3D:
    """The 3-D views' camera: where the testbed's scene says to look from, z up."""
    position, target = scene.eye
    return rrb.EyeControls3D(position=position, look_target=target, eye_up=(0.0, 0.0, 1.0))


# Audit recordings colour each episode by its score: worst red, middling amber, best green.
SCORE_LOW = np.array([215, 50, 40, 255], dtype=np.uint8)
SCORE_MID = np.array([240, 190, 50, 255], dtype=np.uint8)
SCORE_HIGH = np.array([30, 170, 80, 255], dtype=np.uint8)
AUDIT_TABLE_COLUMNS = ["episode_id", "score", "kept", "label"]


def score_colors(quality: np.ndarray) -> np.ndarray:
    """(n, 4) uint8 colours for scores ranked to [0, 1] (0 = worst): red -> amber -> green."""
    q = np.clip(np.asarray(quality, dtype=np.float64), 0.0, 1.0)[:, None]
    low = SCORE_LOW + (SCORE_MID.astype(float) - SCORE_LOW) * (q / 0.5)
    high = SCORE_MID + (SCORE_HIGH.astype(float) - SCORE_MID) * ((q - 0.5) / 0.5)
    return np.where(q < 0.5, low, high).round().astype(np.uint8)
