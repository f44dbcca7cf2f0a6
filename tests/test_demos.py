"""The label wall, the view type, and order invariance of the whole job."""

from __future__ import annotations

import dataclasses
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import study.pipeline.job as job_module
from study.data.defects import DefectParams
from study.data.demos import Dataset, DemoView, LabelTable
from study.learn.curation import CurationConfig
from study.learn.policy import PolicyConfig
from study.metrics import METRICS
from study.pipeline.config import ScaleConfig
from study.pipeline.job import JobSpec, run_job
from study.recording import RerunConfig
from study.sim.env import SimConfig

from .conftest import SUBTLE


def test_a_view_exposes_states_and_actions_only() -> None:
    view = DemoView(np.zeros((5, 3)), np.ones((5, 2)))
    public = {name for name in dir(view) if not name.startswith("__")}
    assert public == {"_states", "_actions", "states", "actions", "length"}
    with pytest.raises(AttributeError):
        view.label = "clean"  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="read-only"):
        view.states[0, 0] = 1.0


def test_demos_carry_no_label_and_views_of_any_shape_are_valid(subtle_pool: Dataset) -> None:
    assert not any("label" in f.name or "defect" in f.name for f in dataclasses.fields(subtle_pool.demos[0]))
    assert DemoView(np.zeros((1, 17)), np.zeros((1, 1))).length == 1
    for bad in [
        (np.zeros((5, 3)), np.zeros((4, 2))),
        (np.zeros(5), np.zeros((5, 2))),
        (np.zeros((0, 3)), np.zeros((0, 2))),
    ]:
        with pytest.raises(ValueError):
            DemoView(*bad)


def test_labels_are_keyed_by_id_not_position(subtle_pool: Dataset) -> None:
    ids = subtle_pool.ids
    reversed_ids = ids[::-1]
    np.testing.assert_array_equal(
        subtle_pool.labels.is_clean(reversed_ids), subtle_pool.labels.is_clean(ids)[::-1]
    )
    with pytest.raises(KeyError, match="no label for demo id 'nope'"):
        subtle_pool.labels["nope"]


def test_a_dataset_needs_one_label_per_demo(subtle_pool: Dataset) -> None:
    labels = dict(subtle_pool.labels)
    labels.pop(subtle_pool.ids[0])
    with pytest.raises(ValueError, match="one label per demo id"):
        Dataset(subtle_pool.demos, LabelTable(labels))


def test_save_and_load_round_trip(subtle_pool: Dataset, tmp_path: Path) -> None:
    subtle_pool.save(tmp_path / "pool.npz")
    loaded = Dataset.load(tmp_path / "pool.npz")
    assert loaded.ids == subtle_pool.ids
    assert dict(loaded.labels) == dict(subtle_pool.labels)
    for a, b in zip(loaded.demos, subtle_pool.demos, strict=True):
        np.testing.assert_array_equal(a.actions, b.actions)


def _spec(tmp_path: Path, metric: str) -> JobSpec:
    return JobSpec(
        regime=SUBTLE,
        metric_name=metric,
        metric=METRICS[metric](),
        seed=4,
        sim=SimConfig(),
        defects=DefectParams(),
        policy=PolicyConfig(steps=40),
        scale=ScaleConfig(name="smoke", pool_size=60, n_train=20, n_rollouts=4, n_eval=4),
        curation=CurationConfig(),
        rerun=RerunConfig(mode="off"),
        out_dir=tmp_path,
        cache_dir=tmp_path / "cache",
        config_hash="test",
    )


@pytest.mark.parametrize("metric", ["iforest", "knn"])
def test_shuffling_demo_order_changes_nothing_downstream(tmp_path: Path, monkeypatch, metric: str) -> None:
    plain = run_job(_spec(tmp_path / "a", metric))
    pool = job_module.load_pool(_spec(tmp_path / "a", metric))
    order = np.random.default_rng(0).permutation(len(pool.demos))
    shuffled = Dataset(tuple(pool.demos[i] for i in order), pool.labels)
    monkeypatch.setattr(job_module, "load_pool", lambda spec: shuffled)
    again = run_job(_spec(tmp_path / "b", metric))
    plain, again = asdict(plain), asdict(again)
    timing = {k for k in plain if k.endswith("seconds") or k.endswith("per_second")}
    assert {k: v for k, v in plain.items() if k not in timing} == {
        k: v for k, v in again.items() if k not in timing
    }
    pd.testing.assert_frame_equal(
        pd.read_csv(tmp_path / "a/scores.csv"), pd.read_csv(tmp_path / "b/scores.csv")
    )
