"""metric.fit_on=clean_set: kNN, the isolation forest and alignment fitted on clean demos drawn apart
from the pool (the follow-up's protocol), each against an independent computation."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import IsolationForest

from study.data.defects import DefectParams, make_dataset
from study.metrics import features
from study.metrics.alignment import Alignment
from study.metrics.base import MetricError
from study.metrics.iforest import IForest
from study.metrics.knn import KNN, trajectory_features
from study.pipeline import pools
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

from .conftest import STRUCTURAL

POOL = make_dataset(STRUCTURAL, DefectParams(), NumpyTestbed(SimConfig()), 30, seed=3)


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory):
    return pools.clean_set(DefectParams(), NumpyTestbed(SimConfig()), 12, 3, tmp_path_factory.mktemp("cache"))


def test_knn_is_minus_the_mean_distance_to_the_k_nearest_clean_demos(clean) -> None:
    views, reference = POOL.views(), clean.views()
    ours = KNN(k=3, fit_on="clean_set").with_reference(reference).score(views)
    fit, scored = trajectory_features(reference, 10), trajectory_features(views, 10)
    mean, sd = fit.mean(axis=0), fit.std(axis=0)
    sd = np.where(sd > 0, sd, 1.0)
    distances = np.linalg.norm(((scored - mean) / sd)[:, None] - ((fit - mean) / sd)[None], axis=2)
    expected = -np.sort(distances, axis=1)[:, :3].mean(axis=1)
    np.testing.assert_allclose(ours, expected, rtol=1e-9, atol=1e-12)


def test_the_forest_and_the_mean_path_are_the_clean_sets(clean) -> None:
    views, reference = POOL.views(), clean.views()
    forest = IForest(n_estimators=50, seed=1, fit_on="clean_set").with_reference(reference)
    fit = features.action_summary(reference)
    grown = IsolationForest(n_estimators=50, random_state=1).fit(fit[features.canonical_order(fit)])
    np.testing.assert_allclose(forest.score(views), grown.score_samples(features.action_summary(views)))
    ref = features.state_paths(reference, 20)
    scale = ref.reshape(-1, ref.shape[2]).std(axis=0)
    path = (features.state_paths(views, 20) - ref.mean(axis=0)) / np.where(scale > 0, scale, 1.0)
    expected = -np.sqrt((path**2).sum(axis=2)).mean(axis=1)
    aligned = Alignment(n_points=20, fit_on="clean_set").with_reference(reference).score(views)
    np.testing.assert_allclose(aligned, expected)


def test_the_pool_default_is_unchanged_and_a_missing_clean_set_is_named() -> None:
    views = POOL.views()
    np.testing.assert_array_equal(KNN(k=3).score(views), KNN(k=3, fit_on="pool").score(views))
    with pytest.raises(MetricError, match="metric.fit_on=clean_set but knn was given no clean set"):
        KNN(fit_on="clean_set").score(views)
    with pytest.raises(ValueError, match="metric.fit_on='labels' is out of range: allowed pool | clean_set"):
        IForest(fit_on="labels")


def test_the_clean_set_is_clean_and_drawn_apart_from_the_pool(clean) -> None:
    assert len(clean.demos) == 12 and all(clean.labels[i].is_clean for i in clean.ids)
    pool_starts = {tuple(d.states[0].round(9)) for d in POOL.demos}
    assert not any(tuple(d.states[0].round(9)) in pool_starts for d in clean.demos)
