"""What every testbed provides, so that data, evaluation and recording never ask which one runs.

A testbed owns its simulator, its scripted expert, the column layout of its states and actions,
its policy observation and its success test. Downstream code takes a `Testbed` and reads its
`Layout`; the NumPy proxy (`study.testbed.numpy_sim`) and MuJoCo's Fetch pick-and-place
(`study.testbed.fetch`) are the two there are.

Episodes start from `starts`, one row per episode drawn by `Testbed.sample_starts` from a
generator the caller seeds: for the NumPy proxy the block's (x, y), for Fetch a reset seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np


@dataclass(frozen=True)
class Layout:
    """Where each quantity sits in a state (B, state_dim), an observation and an action."""

    state_dim: int
    obs_dim: int
    action_dim: int
    ee_position: slice  # state (and observation) columns of the end effector's position (m)
    gripper: int  # state column of the finger closure, 0 open .. 1 closed
    object_position: slice  # state columns of the block's position (m)
    goal: slice | None  # state columns of the goal where it changes per episode, else None
    gripper_target: int  # action column of the finger command
    gripper_open: float  # the command value that opens the fingers
    gripper_closed: float  # the command value that closes them
    translation: slice  # action columns of the end effector's position deltas
    rotation: slice | None  # action columns of the wrist's orientation deltas, if it has them
    translation_unit: float  # metres the end effector is commanded to move per unit of translation action
    action_names: tuple[str, ...]

    @property
    def motion(self) -> slice:
        """The action columns that move the arm (translation, then rotation if any)."""
        stop = self.rotation.stop if self.rotation is not None else self.translation.stop
        return slice(self.translation.start, stop)


@dataclass(frozen=True)
class Scene:
    """What a recording draws as the static world: the workspace box, a fixed goal disc, the camera."""

    workspace_low: tuple[float, float, float]
    workspace_high: tuple[float, float, float]
    goal: tuple[float, float, float] | None  # None where each episode has its own goal (in its states)
    goal_radius: float
    eye: tuple[tuple[float, float, float], tuple[float, float, float]]  # camera position, look target


class BatchState(Protocol):
    """B episodes' state after `t` steps; `grasped` and `object_pos` are privileged."""

    ee_pos: np.ndarray  # (B, 3)
    object_pos: np.ndarray  # (B, 3)
    grasped: np.ndarray  # (B,) bool: the fingers hold the block
    t: int

    def physical(self) -> np.ndarray:
        """(B, state_dim) what a robot log records."""
        ...


class BatchEnv(Protocol):
    """B episodes stepped together; `step` takes the state the last `reset` or `step` returned."""

    def reset(self, starts: np.ndarray) -> Any: ...

    def observe(self, state: Any, noise: np.ndarray) -> np.ndarray:
        """(B, obs_dim) the policy's input; `noise` (B, 3) is this step's error on the block."""
        ...

    def clip_action(self, action: np.ndarray) -> np.ndarray:
        """(B, action_dim) the action the arm executes."""
        ...

    def step(self, state: Any, action: np.ndarray) -> Any: ...

    def success(self, state: Any) -> np.ndarray:
        """(B,) bool: the task is done in this (final) state."""
        ...


class Expert(Protocol):
    """A batched scripted controller with privileged state; `reset(batch)` then `act` each step."""

    def reset(self, batch: int) -> None: ...

    def act(self, state: Any) -> np.ndarray:
        """(B, action_dim) the next action; advances the expert's phases first."""
        ...

    @property
    def carrying(self) -> np.ndarray:
        """(B,) bool: the block is being carried to the goal."""
        ...

    def carry_progress(self, state: Any) -> np.ndarray:
        """(B,) share of the carry covered, in [0, 1]; 0 outside the carry."""
        ...

    def release_coordinate(self, state: Any) -> np.ndarray:
        """(B,) where along the carry the arm is, in the unit of `defects.release_x`."""
        ...


@dataclass(frozen=True)
class PoolFiles:
    """How a testbed's pools are written as dataset files (`study.export`): the robomimic observation
    keys of a state in column order with each column's axis name, and the dataset's descriptions."""

    state_keys: dict[str, slice]
    axes: dict[str, tuple[str, ...]]  # one name per column of each key; ("",) for a key of one column
    task: str
    robot: str
    env_args: dict[str, Any]  # robomimic's env metadata (rollouts need the testbed's own simulator)

    def state_names(self) -> list[str]:
        """One name per state column: ee_pos_x, ..., gripper, object_pos_z."""
        return [f"{key}_{axis}" if axis else key for key in self.state_keys for axis in self.axes[key]]


class Testbed(Protocol):
    """One simulated task: its layout, episodes, expert and static scene.

    What a testbed can or cannot do is declared on it, never asked of its name:
    `release_threshold` is the executed gripper command under which the fingers let go while
    carrying (None where the early-release signature is undefined, e.g. goals that move), and
    `pool_files()` says how `study.export` writes its pools (None: it cannot be exported)."""

    name: str
    layout: Layout
    horizon: int  # control steps per episode
    dt: float  # seconds per control step
    rest_height: float  # the block's centre height when it rests on the table (m)
    release_threshold: float | None

    def key(self) -> dict[str, Any]:
        """Every value a pool built on this testbed depends on (a cache key)."""
        ...

    def sample_starts(self, rng: np.random.Generator, batch: int) -> np.ndarray:
        """(B, k) initial conditions, one row per episode."""
        ...

    def sample_noise(self, rng: np.random.Generator, batch: int) -> np.ndarray:
        """(B, horizon, 3) perception error on the block's position, one draw per step."""
        ...

    def env(self) -> BatchEnv: ...

    def expert(self) -> Expert: ...

    def scene(self) -> Scene: ...

    def pool_files(self) -> PoolFiles | None: ...
