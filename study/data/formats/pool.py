"""A study pool as dataset files: the testbed's demos and hidden labels in LeRobot v3.0 and robomimic form.

Demos are written in demo-id order, so episode i (LeRobot episode_index i,
robomimic demo_i) is the i-th demo id: the order `study.pipeline.job` scores a
pool in. A state keeps its column layout (`study.sim.env`); robomimic stores
it split into named observation keys whose sorted order is that layout, so
the audit's default state (every low-dim `obs/<key>`, sorted) is the study's.
Labels go to `labels.csv` (episode_id, study_id, label) and, in the robomimic
file, to filter keys: `clean`, `defective`, and one per injector.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from study.atomic import atomic_dir, write_text
from study.data.demos import CLEAN, Dataset
from study.data.formats.episodes import Episodes
from study.data.formats.lerobot_write import Layout, write_lerobot
from study.data.formats.robomimic import write_robomimic
from study.sim.env import ACTION_NAMES, EE_ORIENTATION, EE_POSITION, GRIPPER, OBJECT_POSITION, SimConfig

# robomimic observation keys of a state, in column order (their sorted order too).
STATE_KEYS = {
    "ee_pos": EE_POSITION,
    "ee_rot": EE_ORIENTATION,
    "gripper": slice(GRIPPER, GRIPPER + 1),
    "object_pos": OBJECT_POSITION,
}
AXES = {"ee_pos": "xyz", "ee_rot": ("roll", "pitch", "yaw"), "gripper": ("",), "object_pos": "xyz"}
TASK = "pick up the block and place it in the goal disc"
ROBOT = "demo-audit pick-and-place arm (simulated)"
DEFECTIVE = "defective"
LABELS_CSV = "labels.csv"


def state_names() -> list[str]:
    """One name per state column, from the observation keys: ee_pos_x, ..., gripper, object_pos_z."""
    return [f"{key}_{axis}" if axis else key for key in STATE_KEYS for axis in AXES[key]]


def pool_episodes(dataset: Dataset, fps: float) -> Episodes:
    """The pool's demos as episodes 0..n-1, in demo-id order (states and actions only)."""
    demos = sorted(dataset.demos, key=lambda d: d.demo_id)
    return Episodes(
        source=Path("."),
        format="study",
        ids=tuple(d.demo_id for d in demos),
        indices=tuple(range(len(demos))),
        states=tuple(d.states for d in demos),
        actions=tuple(d.actions for d in demos),
        state_features=("state",),
        action_features=("action",),
        action_names=ACTION_NAMES,
        fps=fps,
    )


def label_table(dataset: Dataset) -> pd.DataFrame:
    """episode_id (the index the formats use), study_id, label (defect name or clean), defect steps."""
    ids = sorted(dataset.ids)
    labels = [dataset.labels[i] for i in ids]
    return pd.DataFrame(
        {
            "episode_id": np.arange(len(ids)),
            "study_id": ids,
            "label": [lab.defect for lab in labels],
            "defect_start": [lab.start for lab in labels],
            "defect_stop": [lab.stop for lab in labels],
        }
    )


def label_masks(labels: pd.DataFrame) -> dict[str, list[str]]:
    """robomimic filter keys of the labels: clean, defective, and one per injector."""
    demo = "demo_" + labels["episode_id"].astype(str)
    masks = {CLEAN: list(demo[labels["label"] == CLEAN]), DEFECTIVE: list(demo[labels["label"] != CLEAN])}
    for name in sorted(set(labels["label"]) - {CLEAN}):
        masks[name] = list(demo[labels["label"] == name])
    return masks


def export_pool(
    dataset: Dataset, out_dir: Path, name: str, sim: SimConfig, formats: tuple[str, ...], layout: Layout
) -> dict[str, Path]:
    """Write the pool in `formats` and its labels under `out_dir`; returns the paths written, by kind."""
    fps = 1.0 / sim.dt
    episodes = pool_episodes(dataset, fps)
    labels = label_table(dataset)
    written = {}
    if "lerobot" in formats:
        with atomic_dir(out_dir / f"{name}_lerobot") as tmp:
            write_lerobot(
                tmp,
                episodes,
                state_names=state_names(),
                action_names=ACTION_NAMES,
                fps=fps,
                task=TASK,
                robot_type=ROBOT,
                layout=layout,
            )
        written["lerobot"] = out_dir / f"{name}_lerobot"
    if "robomimic" in formats:
        # robomimic names no env type for a custom simulator; 2 (gym) is the generic one. Training
        # works from the file alone; rollouts need this testbed's simulator.
        env_args = {
            "env_name": "DemoAuditPickPlace",
            "type": 2,
            "env_kwargs": {"control_freq": fps, **asdict(sim)},
        }
        path = out_dir / f"{name}_robomimic.hdf5"
        write_robomimic(path, episodes, obs_keys=STATE_KEYS, env_args=env_args, masks=label_masks(labels))
        written["robomimic"] = path
    write_text(out_dir / LABELS_CSV, labels.to_csv(index=False))
    written["labels"] = out_dir / LABELS_CSV
    return written
