"""A study pool as dataset files: the testbed's demos and hidden labels in LeRobot v3.0 and robomimic form.

Demos are written in demo-id order, so episode i (LeRobot episode_index i,
robomimic demo_i) is the i-th demo id: the order `study.pipeline.job` scores a
pool in. A state keeps its testbed's column layout; robomimic stores it split into the
observation keys the testbed names (`Testbed.pool_files`), whose sorted order is that
layout, so the audit's default state (every low-dim `obs/<key>`, sorted) is the study's.
Labels go to `labels.csv` (episode_id, study_id, label) and, in the robomimic
file, to filter keys: `clean`, `defective`, and one per injector.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from study.atomic import atomic_dir, write_text
from study.data.demos import CLEAN, Dataset
from study.data.formats.episodes import Episodes
from study.data.formats.lerobot_write import FileLayout, write_lerobot
from study.data.formats.robomimic import write_robomimic
from study.testbed import Testbed

DEFECTIVE = "defective"
LABELS_CSV = "labels.csv"


def pool_episodes(dataset: Dataset, fps: float, action_names: tuple[str, ...]) -> Episodes:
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
        action_names=action_names,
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
    dataset: Dataset, out_dir: Path, name: str, testbed: Testbed, formats: tuple[str, ...], layout: FileLayout
) -> dict[str, Path]:
    """Write the pool in `formats` and its labels under `out_dir`; returns the paths written, by kind."""
    files = testbed.pool_files()
    if files is None:
        raise ValueError(f"the {testbed.name} testbed's pools cannot be exported (it declares no pool_files)")
    fps, action_names = 1.0 / testbed.dt, testbed.layout.action_names
    episodes = pool_episodes(dataset, fps, action_names)
    labels = label_table(dataset)
    written = {}
    if "lerobot" in formats:
        with atomic_dir(out_dir / f"{name}_lerobot") as tmp:
            write_lerobot(
                tmp,
                episodes,
                state_names=files.state_names(),
                action_names=action_names,
                fps=fps,
                task=files.task,
                robot_type=files.robot,
                layout=layout,
            )
        written["lerobot"] = out_dir / f"{name}_lerobot"
    if "robomimic" in formats:
        path = out_dir / f"{name}_robomimic.hdf5"
        masks = label_masks(labels)
        write_robomimic(path, episodes, obs_keys=files.state_keys, env_args=files.env_args, masks=masks)
        written["robomimic"] = path
    write_text(out_dir / LABELS_CSV, labels.to_csv(index=False))
    written["labels"] = out_dir / LABELS_CSV
    return written
