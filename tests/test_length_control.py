"""Episode length in a job: the result keys on constructed pools, truncation through the CLI, and the
label wall under a reordering of demo ids."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.checks import ConfigError
from study.data.defects import DefectParams, make_dataset
from study.data.demos import CLEAN, Dataset, DefectLabel, Demo, LabelTable
from study.metrics.detection import auroc
from study.metrics.knn import KNN
from study.pipeline import detection
from study.pipeline.run import main
from study.pipeline.scoring import scored
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

from .conftest import SUBTLE, run_main
from .test_run import job_dir


def _pool(lengths: list[int], labels: list[DefectLabel]) -> Dataset:
    demos = [
        Demo(f"demo-{i:03d}", np.full((t, 3), float(i)), np.zeros((t, 4)), np.zeros((t, 2)))
        for i, t in enumerate(lengths)
    ]
    return Dataset(tuple(demos), LabelTable({d.demo_id: lab for d, lab in zip(demos, labels, strict=True)}))


def test_the_length_keys_of_a_pool_whose_defective_demos_run_to_the_horizon() -> None:
    clean = [DefectLabel(CLEAN)] * 30
    early = [DefectLabel("early_release", start=20, stop=100)] * 15  # changed inside a 50-step window
    late = [DefectLabel("early_release", start=70, stop=100)] * 15  # changed after it
    pool = _pool([60] * 30 + [100] * 30, clean + early + late)
    scores = -np.array([d.length for d in pool.demos], dtype=float)  # "shorter is better"
    whole = detection.length_fields(scores, pool, detection.DetectionConfig(), labelled=True)
    assert whole["length_spearman"] == pytest.approx(-1.0) and whole["length_confound"] == "severe"
    assert (
        whole["auroc_length_matched"] is None
        and "pairs share a length stratum" in (whole["length_notes"]["auroc_length_matched"])
    )
    assert whole["truncate_t"] is None and whole["honest_ceiling"] is None
    cut = detection.DetectionConfig(length_control="truncate", truncate_t=50)
    window = detection.length_fields(scores, pool, cut, labelled=True)
    assert window["truncate_t"] == 50 and window["defects_in_window"] == 0.5
    assert window["honest_ceiling"] == 0.75  # half the defects visible: 0.5 + 0.5 / 2
    none = detection.length_fields(np.zeros(60), pool, detection.DetectionConfig(), labelled=False)
    assert none["length_spearman"] is None and "nothing to detect" in none["length_notes"]["length_spearman"]


def test_truncation_shows_each_metric_only_the_first_steps() -> None:
    pool = _pool([10, 4, 30], [DefectLabel(CLEAN)] * 3)
    shown = detection.shown_pool(pool, detection.DetectionConfig(length_control="truncate", truncate_t=5))
    assert [d.length for d in shown.demos] == [5, 4, 5] and shown.ids == pool.ids
    assert np.array_equal(shown.demos[2].states, pool.demos[2].states[:5])
    assert detection.shown_pool(pool, detection.DetectionConfig()) is pool
    with pytest.raises(ConfigError, match="detection.truncate_t=31 is longer than every demo .* at most 30"):
        detection.truncated_demos(pool.demos, 31)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["detection.length_control=truncate"], "needs detection.truncate_t=<steps>"),
        (["detection.length_control=truncate", "detection.truncate_t=1"], "allowed integers >= 2"),
        (["detection.length_control=truncate", "detection.truncate_t=true"], "truncate_t"),
        (["detection.length_control=truncate", "detection.truncate_t=101"], "choose at most 100"),
        (["detection.length_control=cut"], "allowed none | truncate"),
    ],
)
def test_a_bad_length_control_is_refused_before_any_work(tmp_path: Path, capsys, overrides, message) -> None:
    done = run_main(
        main, "metric=knn", "scale=smoke", *overrides, f"paths.outputs={tmp_path}", capture=capsys
    )
    assert done.returncode != 0 and message in done.stderr
    assert not (tmp_path / "runs").exists()


def test_a_truncated_job_has_a_folder_of_its_own_and_reports_its_window(tmp_path: Path, capsys) -> None:
    common = ("metric=knn", "regime=subtle", "scale=smoke", "stage=detect", f"paths.outputs={tmp_path}")
    assert run_main(main, *common, capture=capsys).returncode == 0
    cut = ("detection.length_control=truncate", "detection.truncate_t=40")
    assert run_main(main, *common, *cut, capture=capsys).returncode == 0
    whole = job_dir(tmp_path, "subtle", "knn", variant="stage=detect")
    window = job_dir(tmp_path, "subtle", "knn", variant="stage=detect," + ",".join(cut))
    a, b = (json.loads((d / "result.json").read_text()) for d in (whole, window))
    assert a["truncate_t"] is None and b["truncate_t"] == 40 and a["auroc"] != b["auroc"]
    assert 0.5 <= b["honest_ceiling"] <= 1 and b["defects_in_window"] is not None
    for result in (a, b):
        assert result["length_confound"] in ("none", "mild", "moderate", "severe")
        assert -1 <= result["length_spearman"] <= 1 and 0 <= result["auroc_length_matched"] <= 1
    scores = pd.read_csv(window / "scores.csv")
    assert (
        scores["length"].max() == 100 and scores["length"].min() < 100
    )  # whole lengths, truncation demos cut


def test_a_lexicographic_reordering_of_demo_ids_changes_no_auroc() -> None:
    """Labels are joined by id, never by position: a pool loaded in `demo_0, demo_1, demo_10, ...`
    order scores and judges as in numeric order (the follow-up's released scores did not)."""
    pool = make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 40, seed=3)
    renamed = {d.demo_id: f"demo_{i}" for i, d in enumerate(pool.demos)}
    numeric = Dataset(
        tuple(Demo(renamed[d.demo_id], d.states, d.observations, d.actions) for d in pool.demos),
        LabelTable({renamed[i]: pool.labels[i] for i in pool.ids}),
    )
    lexicographic = Dataset(tuple(sorted(numeric.demos, key=lambda d: d.demo_id)), numeric.labels)
    assert numeric.ids != lexicographic.ids  # demo_10 now comes before demo_2
    results = []
    for dataset in (numeric, lexicographic):
        values = scored(KNN(k=5), dataset).scores
        results.append(auroc(values, dataset.labels.is_clean(dataset.ids)))
    assert results[0] == results[1]
