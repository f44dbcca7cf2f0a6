"""Keeping the top fraction, sampling exactly N, and the oracle's path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.data.defects import RegimeConfig
from study.data.demos import Dataset
from study.learn.curation import keep_top, oracle_scores, rank_demos, resolve_keep_fraction, sample_training
from study.pipeline.job import run_job

from .test_demos import _spec


def test_rank_and_keep_the_top_fraction() -> None:
    table = keep_top(rank_demos(["c", "a", "b", "d"], np.array([0.1, 0.9, 0.9, -1.0])), 0.5)
    assert list(table["demo_id"]) == ["a", "b", "c", "d"]  # tie broken by id
    assert list(table["rank"]) == [1, 2, 3, 4]
    assert list(table["kept"]) == [True, True, False, False]


def test_default_keep_fraction_is_one_minus_contamination() -> None:
    assert resolve_keep_fraction(None, 0.4) == pytest.approx(0.6)
    assert resolve_keep_fraction(0.8, 0.4) == 0.8
    for bad in (0.0, 1.5, -0.2):
        with pytest.raises(ValueError, match=f"curation.keep_fraction={bad}"):
            resolve_keep_fraction(bad, 0.4)


def test_sample_is_exactly_n_from_the_kept_pool_only() -> None:
    kept = [f"k{i}" for i in range(30)]
    sample = sample_training(kept, 20, np.random.default_rng(0))
    assert len(sample) == len(set(sample)) == 20 and set(sample) <= set(kept)
    assert sample == sample_training(kept[::-1], 20, np.random.default_rng(0))  # order-free
    with pytest.raises(ValueError, match="scale.n_train=31 is larger than the kept pool"):
        sample_training(kept, 31, np.random.default_rng(0))


def test_oracle_scores_keep_exactly_the_clean_demos(subtle_pool: Dataset) -> None:
    scores = oracle_scores(subtle_pool.ids, subtle_pool.labels)
    table = keep_top(rank_demos(subtle_pool.ids, scores), 0.6)
    kept = set(table.loc[table["kept"], "demo_id"])
    assert kept == {i for i in subtle_pool.ids if subtle_pool.labels[i].is_clean}


def test_oracle_job_trains_on_no_defective_demo_and_none_on_the_whole_pool(tmp_path: Path) -> None:
    spec = _spec(tmp_path / "oracle", "knn")
    spec.metric_name, spec.metric = "oracle", None
    result = run_job(spec)
    scores = pd.read_csv(tmp_path / "oracle/scores.csv")
    assert (scores.loc[scores["trained"], "defect"] == "clean").all()
    assert scores["trained"].sum() == result.n_train_demos == 20
    assert result.train_defect_share == 0.0 and result.auroc == 1.0
    spec = _spec(tmp_path / "none", "knn")
    spec.metric_name, spec.metric = "none", None
    result = run_job(spec)
    assert result.auroc is None and result.n_kept == 60
    assert 0 < result.train_defect_share < 1


def test_a_clean_pool_runs_and_reports_no_auroc(tmp_path: Path) -> None:
    spec = _spec(tmp_path, "knn")
    spec.regime = RegimeConfig("clean", [], contamination=0.0)
    result = run_job(spec)
    assert result.auroc is None and result.auroc_by_defect == {}
    assert result.train_defect_share == 0.0 and result.n_kept == 60
