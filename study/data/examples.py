"""A pool's examples: one demo of each kind (clean, then each injector), saved beside a job's scores.

The report pages draw what a defect looks like from these files, so a page never rebuilds a pool:
the first demo by id of each label, its states, actions and label, in one small `.npz`.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from study.atomic import atomic_path
from study.data.demos import CLEAN, Dataset, DefectLabel, Demo


def examples_of(dataset: Dataset) -> list[tuple[Demo, DefectLabel]]:
    """The first demo by id of each label in the pool, clean first, then the labels in name order."""
    first: dict[str, Demo] = {}
    for demo in sorted(dataset.demos, key=lambda d: d.demo_id):
        first.setdefault(dataset.labels[demo.demo_id].defect, demo)
    kinds = sorted(first, key=lambda kind: (kind != CLEAN, kind))
    return [(first[kind], dataset.labels[first[kind].demo_id]) for kind in kinds]


def write_examples(path: Path, dataset: Dataset) -> None:
    """The pool's examples as one `.npz`, written atomically."""
    arrays: dict[str, np.ndarray] = {}
    labels = []
    for i, (demo, label) in enumerate(examples_of(dataset)):
        arrays[f"states_{i}"], arrays[f"actions_{i}"] = demo.states, demo.actions
        labels.append({"demo_id": demo.demo_id, "defect": label.defect, "start": label.start,
                       "stop": label.stop, "params": dict(label.params)})  # fmt: skip
    arrays["labels"] = np.array(json.dumps(labels))
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(buffer.getvalue())


def read_examples(path: Path) -> list[tuple[Demo, DefectLabel]]:
    """What `write_examples` wrote (a demo's observations are not kept: its states stand in)."""
    with np.load(path) as arrays:
        labels = json.loads(str(arrays["labels"]))
        out = []
        for i, entry in enumerate(labels):
            states, actions = arrays[f"states_{i}"], arrays[f"actions_{i}"]
            demo = Demo(entry["demo_id"], states, states, actions)
            out.append((demo, DefectLabel(entry["defect"], entry["start"], entry["stop"], entry["params"])))
    return out
