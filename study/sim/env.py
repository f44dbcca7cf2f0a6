"""Batched NumPy pick-and-place simulator (single arm, ALOHA-like).

One `step` advances B environments with array operations only. The arm is an
end-effector controlled by position/orientation deltas; the gripper tracks a
commanded closure in [0, 1] at most `gripper_speed` per step. A block is
grasped when the fingers close on it (the closure crosses `contact_closure`
near it), carried while held, and falls to the table when the fingers open
below `contact_closure`. `SimConfig.gripper` picks how fingers meet the block:

- `compliant`: the closure is the motor's reading and keeps moving past first
  contact, so while the block is held it follows the command (the paper's
  testbed as first built here);
- `rigid`: the fingers stop at the block, so while it is held the closure reads
  the block's width (`contact_closure`) whatever the command above it, as a
  parallel gripper's encoder does;
- `binary`: rigid fingers driven the robosuite / robomimic / LIBERO way: the
  command only sets a direction (close above `gripper_threshold`, else open) and
  the fingers move at their speed limit.

Action (7): d_position (3, m), d_orientation (3, rad), gripper target (1).
Observation (11): ee position (3), ee orientation (3), gripper closure (1),
object position + N(0, obs_noise^2) drawn fresh every step (3), t / horizon (1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from study.checks import require_all

ACTION_DIM = 7
OBS_DIM = 11
STATE_DIM = 10  # ee position (3), ee orientation (3), gripper (1), object position (3)

# Column layout of a state (and of the first STATE_DIM columns of an observation), and of an action.
EE_POSITION = slice(0, 3)
EE_ORIENTATION = slice(3, 6)
GRIPPER = 6
OBJECT_POSITION = slice(7, 10)
GRIPPER_TARGET = 6  # action column of the commanded closure
ACTION_NAMES = ("d_x", "d_y", "d_z", "d_roll", "d_pitch", "d_yaw", "gripper_target")
GRIPPER_MODELS = ("compliant", "rigid", "binary")  # see the module docstring


@dataclass
class SimConfig:
    """Physical parameters; `conf/sim/compliant.yaml` gives the reason for each."""

    horizon: int = 100
    dt: float = 0.05
    max_translation: float = 0.02
    max_rotation: float = 0.1
    gripper_speed: float = 0.25
    contact_closure: float = 0.75
    gripper: str = "rigid"  # conf/config.yaml's sim=rigid; sim=compliant is the motor-reading model
    gripper_threshold: float = 0.5
    grasp_radius: float = 0.04
    object_half_height: float = 0.02
    gravity: float = 9.81
    obs_noise: float = 0.03
    goal: tuple[float, float] = (0.15, 0.0)
    goal_radius: float = 0.05
    object_x: tuple[float, float] = (-0.2, -0.05)
    object_y: tuple[float, float] = (-0.15, 0.15)
    home: tuple[float, float, float] = (0.0, 0.0, 0.2)
    workspace_low: tuple[float, float, float] = (-0.3, -0.3, 0.0)
    workspace_high: tuple[float, float, float] = (0.3, 0.3, 0.4)

    def __post_init__(self) -> None:
        checks = {
            "horizon": (self.horizon > 0, "> 0"),
            "dt": (self.dt > 0, "> 0"),
            "obs_noise": (self.obs_noise >= 0, ">= 0"),
            "max_translation": (self.max_translation > 0, "> 0"),
            "max_rotation": (self.max_rotation > 0, "> 0"),
            "gripper_speed": (0 < self.gripper_speed <= 1, "in (0, 1]"),
            "contact_closure": (0 < self.contact_closure < 1, "in (0, 1)"),
            "goal_radius": (self.goal_radius > 0, "> 0"),
            "gripper": (self.gripper in GRIPPER_MODELS, f"one of {', '.join(GRIPPER_MODELS)}"),
            "gripper_threshold": (0 < self.gripper_threshold < 1, "in (0, 1)"),
        }
        require_all("sim", self, checks)


@dataclass
class SimState:
    """Full state of B environments. `object_pos` and `grasped` are privileged."""

    ee_pos: np.ndarray  # (B, 3)
    ee_rot: np.ndarray  # (B, 3) roll, pitch, yaw
    gripper: np.ndarray  # (B,) closure, 0 open .. 1 closed
    object_pos: np.ndarray  # (B, 3)
    object_vz: np.ndarray  # (B,) vertical speed while falling
    grasped: np.ndarray  # (B,) bool
    t: int = 0

    @property
    def batch(self) -> int:
        return self.ee_pos.shape[0]

    def physical(self) -> np.ndarray:
        """(B, STATE_DIM) configuration a robot log would record: no grasp flag."""
        return np.concatenate([self.ee_pos, self.ee_rot, self.gripper[:, None], self.object_pos], axis=1)


def finger_stop(config: SimConfig, grasped: np.ndarray) -> np.ndarray:
    """(B,) the largest closure the fingers can reach: the block's width while rigid fingers
    hold it, fully closed otherwise."""
    rigid = config.gripper != "compliant"
    return np.where(rigid & np.asarray(grasped, dtype=bool), config.contact_closure, 1.0)


class PickPlaceEnv:
    """B pick-and-place episodes stepped together."""

    def __init__(self, config: SimConfig) -> None:
        self.config = config
        self._low = np.asarray(config.workspace_low)
        self._high = np.asarray(config.workspace_high)

    def sample_objects(self, rng: np.random.Generator, batch: int) -> np.ndarray:
        """(B, 2) random block start positions on the table."""
        c = self.config
        return np.stack([rng.uniform(*c.object_x, size=batch), rng.uniform(*c.object_y, size=batch)], axis=1)

    def sample_noise(self, rng: np.random.Generator, batch: int) -> np.ndarray:
        """(B, T, 3) perception noise on the object estimate, one draw per step."""
        return rng.normal(0.0, self.config.obs_noise, (batch, self.config.horizon, 3))

    def reset(self, object_xy: np.ndarray) -> SimState:
        """Arm at home, fingers open, one block per row of `object_xy` (B, 2)."""
        c = self.config
        batch = len(object_xy)
        obj = np.column_stack([object_xy, np.full(batch, c.object_half_height)])
        return SimState(
            ee_pos=np.tile(np.asarray(c.home, dtype=float), (batch, 1)),
            ee_rot=np.zeros((batch, 3)),
            gripper=np.zeros(batch),
            object_pos=obj,
            object_vz=np.zeros(batch),
            grasped=np.zeros(batch, dtype=bool),
        )

    def observe(self, state: SimState, noise: np.ndarray) -> np.ndarray:
        """(B, OBS_DIM) policy observation; `noise` (B, 3) is this step's perception error."""
        noisy_obj = state.object_pos + noise
        time = np.full((state.batch, 1), state.t / self.config.horizon)
        return np.concatenate([state.ee_pos, state.ee_rot, state.gripper[:, None], noisy_obj, time], axis=1)

    def clip_action(self, action: np.ndarray) -> np.ndarray:
        """The action the arm executes: deltas within the speed limits, the gripper command in
        [0, 1] (0 or 1 under `binary`, where it only sets a direction)."""
        c = self.config
        out = np.empty_like(action, dtype=float)
        out[:, :3] = np.clip(action[:, :3], -c.max_translation, c.max_translation)
        out[:, 3:6] = np.clip(action[:, 3:6], -c.max_rotation, c.max_rotation)
        if c.gripper == "binary":
            out[:, 6] = (action[:, 6] > c.gripper_threshold).astype(float)
        else:
            out[:, 6] = np.clip(action[:, 6], 0.0, 1.0)
        return out

    def step(self, state: SimState, action: np.ndarray) -> SimState:
        """Advance every environment by one control step (action is clipped)."""
        c = self.config
        a = self.clip_action(action)
        ee = np.clip(state.ee_pos + a[:, :3], self._low, self._high)
        rot = state.ee_rot + a[:, 3:6]
        gripper = state.gripper + np.clip(a[:, 6] - state.gripper, -c.gripper_speed, c.gripper_speed)

        touching = gripper >= c.contact_closure
        near = np.linalg.norm(state.object_pos - ee, axis=1) <= c.grasp_radius
        # Fingers that close on the block grab it; fingers that open let it go.
        grasped = touching & (state.grasped | (near & (state.gripper < c.contact_closure)))
        gripper = np.minimum(gripper, finger_stop(c, grasped))

        obj = state.object_pos.copy()
        vz = state.object_vz.copy()
        obj[grasped] = ee[grasped]
        vz[grasped] = 0.0
        free = ~grasped
        vz[free] -= c.gravity * c.dt
        obj[free, 2] += vz[free] * c.dt
        landed = free & (obj[:, 2] <= c.object_half_height)
        obj[landed, 2] = c.object_half_height
        vz[landed] = 0.0
        return SimState(ee, rot, gripper, obj, vz, grasped, state.t + 1)

    def success(self, state: SimState) -> np.ndarray:
        """(B,) bool: block released and resting inside the goal disc."""
        c = self.config
        resting = ~state.grasped & np.isclose(state.object_pos[:, 2], c.object_half_height)
        in_goal = np.linalg.norm(state.object_pos[:, :2] - np.asarray(c.goal), axis=1) <= c.goal_radius
        return resting & in_goal
