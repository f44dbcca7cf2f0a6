"""B episodes of gymnasium-robotics' Fetch pick-and-place, stepped together.

MuJoCo steps one `MjData` at a time, so a batch is B `MjData` of one model: the env is built once
per process (about a second) and each episode gets its own data, reset by the env's own
`reset(seed=...)` and stepped by its own `step`, with the episode's data and goal swapped in.
An episode's numbers then depend on its seed and actions only, never on the batch it runs in.

State (10): gripper position (3), finger closure 0 open .. 1 closed (1), block position (3),
goal (3). Observation (11): gripper position, closure, block position + perception noise, goal,
t / horizon. Action (4): the env's own, dx, dy, dz in [-1, 1] (5 cm per unit) and the fingers
(+1 opens, -1 closes). Success is the env's test: the block within `distance_threshold` of the goal.
"""

from __future__ import annotations

import contextlib
import io
import sys
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from study.testbed.interface import Layout

STATE_DIM, OBS_DIM, ACTION_DIM = 10, 11, 4
LAYOUT = Layout(
    state_dim=STATE_DIM,
    obs_dim=OBS_DIM,
    action_dim=ACTION_DIM,
    ee_position=slice(0, 3),
    gripper=3,
    object_position=slice(4, 7),
    goal=slice(7, 10),
    gripper_target=3,
    gripper_open=1.0,
    gripper_closed=-1.0,
    translation=slice(0, 3),
    rotation=None,  # the env holds the wrist's orientation fixed
    translation_unit=0.05,  # the env scales a position action by 5 cm
    action_names=("d_x", "d_y", "d_z", "fingers"),
)
FINGER_SPAN = 0.1  # the two finger joints open 5 cm each
FINGER_JOINTS = ("robot0:l_gripper_finger_joint", "robot0:r_gripper_finger_joint")
SEED_HIGH = 2**32  # a reset seed is drawn in [0, 2^32)


def _quiet_import_of_gymnasium_robotics() -> Any:
    """gymnasium_robotics, imported without the notice it prints about its Adroit envs' rewards
    (envs this study never uses, and nothing a user can act on); any other output passes through."""
    with contextlib.redirect_stderr(io.StringIO()) as caught:
        import gymnasium_robotics
    sys.stderr.write("".join(line for line in caught.getvalue().splitlines(True) if "Adroit" not in line))
    return gymnasium_robotics


@cache
def fetch_env(env_id: str) -> Any:
    """The unwrapped env of `env_id`, built once per process (rendering off: no display needed)."""
    import gymnasium as gym

    gym.register_envs(_quiet_import_of_gymnasium_robotics())
    try:
        wrapped = gym.make(env_id)
    except gym.error.Error as err:
        raise ValueError(
            f"testbed.options.env_id={env_id!r} is not a gymnasium-robotics env ({err}); "
            "use FetchPickAndPlace-v4"
        ) from err
    env = wrapped.unwrapped
    env.horizon = int(wrapped.spec.max_episode_steps)  # the TimeLimit's episode length, kept on the env
    return env


@dataclass
class FetchState:
    """A snapshot of B episodes after `t` steps."""

    ee_pos: np.ndarray  # (B, 3) the grip site between the fingers
    closure: np.ndarray  # (B,) 0 open .. 1 closed
    object_pos: np.ndarray  # (B, 3)
    goal: np.ndarray  # (B, 3)
    grasped: np.ndarray  # (B,) both fingers touch the block
    t: int = 0

    @property
    def batch(self) -> int:
        return len(self.ee_pos)

    def physical(self) -> np.ndarray:
        return np.concatenate([self.ee_pos, self.closure[:, None], self.object_pos, self.goal], axis=1)


class FetchBatch:
    """B Fetch episodes; `step` must be given the state the last `reset` or `step` returned."""

    def __init__(self, env_id: str, horizon: int) -> None:
        import mujoco

        self._mujoco = mujoco
        self.env = fetch_env(env_id)
        self.horizon = horizon
        model = self.env.model
        geom = mujoco.mjtObj.mjOBJ_GEOM
        self._fingers = {
            mujoco.mj_name2id(model, geom, f"robot0:{side}_gripper_finger_link") for side in ("l", "r")
        }
        self._block = mujoco.mj_name2id(model, geom, "object0")
        site = mujoco.mjtObj.mjOBJ_SITE
        self._grip_site = mujoco.mj_name2id(model, site, "robot0:grip")
        self._block_site = mujoco.mj_name2id(model, site, "object0")
        joint = mujoco.mjtObj.mjOBJ_JOINT
        self._finger_qpos = [model.jnt_qposadr[mujoco.mj_name2id(model, joint, j)] for j in FINGER_JOINTS]
        self._data: list[Any] = []
        self._goals = np.zeros((0, 3))
        self._t = 0

    def reset(self, starts: np.ndarray) -> FetchState:
        """One episode per row of `starts` (B, 1): the env's reset under that seed."""
        env, self._data, goals = self.env, [], []
        for seed in np.asarray(starts, dtype=np.int64)[:, 0]:
            env.data = self._mujoco.MjData(env.model)
            env.reset(seed=int(seed))
            self._data.append(env.data)
            goals.append(env.goal.copy())
        self._goals = np.array(goals)
        self._t = 0
        return self._read()

    def clip_action(self, action: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(action, dtype=float), -1.0, 1.0)

    def step(self, state: FetchState, action: np.ndarray) -> FetchState:
        if state.t != self._t:
            raise ValueError(f"FetchBatch.step got the state of step {state.t}, but it is at step {self._t}")
        env = self.env
        for data, goal, a in zip(self._data, self._goals, self.clip_action(action), strict=True):
            env.data, env.goal = data, goal
            env.step(a)
        self._t += 1
        return self._read()

    def observe(self, state: FetchState, noise: np.ndarray) -> np.ndarray:
        time = np.full((state.batch, 1), state.t / self.horizon)
        noisy = state.object_pos + noise
        return np.concatenate([state.ee_pos, state.closure[:, None], noisy, state.goal, time], axis=1)

    def success(self, state: FetchState) -> np.ndarray:
        distance = np.linalg.norm(state.object_pos - state.goal, axis=1)
        return distance < self.env.distance_threshold

    def _read(self) -> FetchState:
        ee, closure, obj, grasped = [], [], [], []
        for data in self._data:
            ee.append(data.site_xpos[self._grip_site].copy())
            obj.append(data.site_xpos[self._block_site].copy())
            closure.append(1.0 - float(data.qpos[self._finger_qpos].sum()) / FINGER_SPAN)
            grasped.append(self._holds(data))
        return FetchState(
            np.array(ee),
            np.clip(np.array(closure), 0.0, 1.0),
            np.array(obj),
            self._goals.copy(),
            np.array(grasped, dtype=bool),
            self._t,
        )

    def _holds(self, data: Any) -> bool:
        """Both fingers are in contact with the block."""
        touching = set()
        for contact in data.contact[: data.ncon]:
            pair = {int(contact.geom1), int(contact.geom2)}
            if self._block in pair:
                touching |= pair & self._fingers
        return touching == self._fingers
