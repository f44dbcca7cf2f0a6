"""Reports read what a job saved: one demo of each kind of its pool, never a pool rebuilt."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

from study.data.defects import DefectParams, make_dataset
from study.data.examples import examples_of, read_examples, write_examples
from study.pipeline.config import PROJECT_ROOT
from study.testbed import NumpyTestbed, SimConfig

from .conftest import SUBTLE

REBUILDERS = {
    "study.pipeline.job",
    "study.pipeline.pools",
    "study.data.defects.make_dataset",
    "study.pipeline.run",
}


def test_the_saved_examples_are_the_first_demo_of_each_kind(tmp_path: Path) -> None:
    pool = make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 30, seed=4)
    write_examples(tmp_path / "examples.npz", pool)
    saved = read_examples(tmp_path / "examples.npz")
    assert [label.defect for _, label in saved] == ["clean", "action_noise", "detour", "tremor", "truncation"]
    for (demo, label), (want, want_label) in zip(saved, examples_of(pool), strict=True):
        first = min(d.demo_id for d in pool.demos if pool.labels[d.demo_id].defect == label.defect)
        assert demo.demo_id == first == want.demo_id and label == want_label
        np.testing.assert_array_equal(demo.states, want.states)
        np.testing.assert_array_equal(demo.actions, want.actions)


def _imported(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
    return names


def test_no_report_module_or_chapter_can_rebuild_a_pool() -> None:
    sources = [
        *sorted((PROJECT_ROOT / "study" / "report").glob("*.py")),
        *sorted((PROJECT_ROOT / "notebooks").glob("*.py")),
    ]
    found = {str(p.relative_to(PROJECT_ROOT)): sorted(_imported(p) & REBUILDERS) for p in sources}
    assert {k: v for k, v in found.items() if v} == {}
