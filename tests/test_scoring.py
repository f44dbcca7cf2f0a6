"""A study metric scores a pool once per process: the ensemble's isolation forest is the `iforest`
job's, and what a job gets from the memo is what it would compute alone."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
from sklearn.ensemble import IsolationForest

from study.data.demos import Dataset
from study.metrics.ensemble import Ensemble
from study.metrics.iforest import IForest
from study.pipeline import scoring
from study.pipeline.job import prepare_job
from study.pipeline.run import build_spec


@pytest.fixture
def forest_fits(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Counts `IsolationForest.fit` calls; the memo starts empty."""
    monkeypatch.setattr(scoring, "_memo", type(scoring._memo)())
    fits: list[int] = []
    fit = IsolationForest.fit

    def counting(self, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
        fits.append(1)
        return fit(self, *args, **kwargs)

    monkeypatch.setattr(IsolationForest, "fit", counting)
    return fits


@pytest.mark.parametrize("combine", ["rank_mean", "zscore_mean", "weighted_raw"])
def test_an_ensemble_through_the_memo_scores_what_it_scores_alone(
    structural_pool: Dataset, forest_fits: list[int], combine: str
) -> None:
    ensemble = Ensemble(seed=5, combine=combine)
    alone = ensemble.score(structural_pool.views())
    assert len(forest_fits) == 1
    memo = scoring.scored(ensemble, structural_pool)
    np.testing.assert_array_equal(memo.scores, alone)
    assert len(forest_fits) == 2  # its member once more, into the memo
    again = scoring.scored(IForest(seed=5), structural_pool)
    assert len(forest_fits) == 2  # the `iforest` metric with the member's options: from the memo
    np.testing.assert_array_equal(again.scores, IForest(seed=5).score(structural_pool.views()))
    assert memo.seconds >= again.seconds > 0  # the ensemble's cost counts its members' own
    with pytest.raises(ValueError, match="read-only"):
        again.scores[0] = 0.0  # a job cannot change what the next one gets


def test_another_pool_or_other_options_are_scored_anew(
    structural_pool: Dataset, forest_fits: list[int]
) -> None:
    scoring.scored(IForest(seed=5), structural_pool)
    scoring.scored(IForest(seed=6), structural_pool)
    scoring.scored(IForest(seed=5, n_estimators=50), structural_pool)
    twin = copy.deepcopy(structural_pool)  # equal demos, another pool object
    np.testing.assert_array_equal(
        scoring.scored(IForest(seed=5), twin).scores, scoring.scored(IForest(seed=5), structural_pool).scores
    )
    assert len(forest_fits) == 4


def test_a_metric_from_outside_the_study_is_scored_each_time(structural_pool: Dataset) -> None:
    calls: list[int] = []

    class Outside:
        name = "outside"

        def score(self, views):  # noqa: ANN001, ANN202
            calls.append(1)
            return np.arange(len(views), dtype=float)

    for _ in range(2):
        scoring.scored(Outside(), structural_pool)
    assert len(calls) == 2


def test_a_pools_iforest_and_ensemble_jobs_fit_one_forest(
    compose,  # noqa: ANN001
    tmp_path: Path,
    forest_fits: list[int],
) -> None:
    def job(metric: str):  # noqa: ANN202
        cfg = compose("scale=smoke", "regime=subtle", f"metric={metric}", f"paths.outputs={tmp_path}")
        return prepare_job(build_spec(cfg, tmp_path / metric))

    forest, ensemble = job("iforest"), job("ensemble")
    assert len(forest_fits) == 1
    assert forest.curated.dataset is ensemble.curated.dataset  # the process's pool, loaded once
    alone = Ensemble(seed=ensemble.spec.seed, rate_hz=ensemble.spec.metric.rate_hz)
    np.testing.assert_array_equal(ensemble.curated.scores, alone.score(ensemble.curated.dataset.views()))
    assert ensemble.fields["score_seconds"] >= forest.fields["score_seconds"]
