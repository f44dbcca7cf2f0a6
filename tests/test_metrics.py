"""Behaviour of the curation metrics on hand-built views (no simulator)."""

from __future__ import annotations

import numpy as np
import pytest

from study.data.demos import DemoView
from study.metrics import METRICS, features, metric_named
from study.metrics.base import MetricError, checked_scores
from study.metrics.ensemble import Ensemble, rank_normalise
from study.metrics.entropy import Entropy
from study.metrics.features import Ragged, differences, resample, summary
from study.metrics.iforest import IForest
from study.metrics.knn import KNN, mean_neighbour_distance
from study.metrics.length import Length
from study.metrics.smoothness import Smoothness, sparc

pytestmark = pytest.mark.usefixtures("one_torch_thread")
RATE = 20.0
# Metrics that score any views; those that roll out in the simulator (`needs_env`) need its state
# layout and are tested on simulated pools in test_policy_metrics.py.
ANY_VIEWS = sorted(name for name, cls in METRICS.items() if not getattr(cls, "needs_env", False))
# Options that point a metric at columns the random views below have (4 state, 2 action columns).
FOR_RANDOM_VIEWS = {"gripper_timing": {"state_column": 3, "action_column": 1}}


def bell_path(steps: int, jitter: float = 0.0, seed: int = 0) -> np.ndarray:
    """(steps, 3) minimum-jerk-like reach along x, optionally with white position jitter."""
    s = np.linspace(0.0, 1.0, steps)
    x = 10 * s**3 - 15 * s**4 + 6 * s**5
    path = np.stack([0.3 * x, 0.1 * x, np.zeros(steps)], axis=1)
    return path + jitter * np.random.default_rng(seed).normal(size=path.shape)


def view(states: np.ndarray, actions: np.ndarray | None = None) -> DemoView:
    return DemoView(states, np.zeros((len(states), 2)) if actions is None else actions)


def random_views(
    n: int, rng: np.random.Generator, steps: int = 40, d_s: int = 4, d_a: int = 2
) -> list[DemoView]:
    return [
        DemoView(rng.normal(size=(steps, d_s)).cumsum(axis=0), rng.normal(size=(steps, d_a)))
        for _ in range(n)
    ]


def test_sparc_matches_published_gaussian_reference() -> None:
    t = np.arange(-1, 1, 0.01)
    value = sparc(np.exp(-5 * t**2), rate_hz=100.0, padlevel=4, fc=10.0, amp_th=0.05)
    assert value == pytest.approx(-1.41403, abs=1e-4)


def test_sparc_rejects_motionless_and_empty_profiles() -> None:
    with pytest.raises(ValueError, match="all-zero"):
        sparc(np.zeros(10), RATE)
    with pytest.raises(ValueError, match="non-empty"):
        sparc(np.zeros(0), RATE)


def test_smooth_reach_beats_jittered_reach() -> None:
    smooth, jittered = bell_path(60), bell_path(60, jitter=0.003)
    scores = Smoothness(rate_hz=RATE).score([view(smooth), view(jittered)])
    assert scores[0] > scores[1]


def test_smoothness_reads_configured_ee_columns() -> None:
    smooth, jittered = bell_path(60), bell_path(60, jitter=0.003)
    # ee position in columns 1..3, a jittered distractor in column 0 that must be ignored.
    states = [np.column_stack([jittered[:, 0], smooth]), np.column_stack([smooth[:, 0], jittered])]
    scores = Smoothness(rate_hz=RATE, ee_columns=[1, 2, 3]).score([view(s) for s in states])
    assert scores[0] > scores[1]


def test_smoothness_rejects_one_step_demo_and_bad_columns() -> None:
    with pytest.raises(ValueError, match="T >= 2"):
        Smoothness().score([view(bell_path(30)), view(bell_path(1))])
    with pytest.raises(ValueError, match="metric.ee_columns"):
        Smoothness(ee_columns=[0, 5]).score([view(bell_path(30))])


def test_entropy_ranks_noisier_actions_higher() -> None:
    rng = np.random.default_rng(0)
    base = np.sin(np.linspace(0, 3, 50))[:, None] * np.ones((1, 3))
    views = [view(np.zeros((50, 2)), base + s * rng.normal(size=base.shape)) for s in (0.0, 0.1, 0.5)]
    assert list(np.argsort(Entropy().score(views))) == [0, 1, 2]


def test_length_ranks_truncated_lower_and_ties_equal_lengths() -> None:
    full, cut = bell_path(100), bell_path(100)[:48]
    assert np.argmin(Length().score([view(full), view(cut), view(full)])) == 1
    assert np.ptp(Length().score([view(full)] * 4)) == 0


def test_iforest_gives_action_outlier_the_lowest_score() -> None:
    rng = np.random.default_rng(1)
    views = [view(np.zeros((40, 3)), 0.1 * rng.normal(size=(40, 2))) for _ in range(40)]
    spike = 0.1 * rng.normal(size=(40, 2))
    spike[20] = 3.0
    views.insert(17, view(np.zeros((40, 3)), spike))
    assert np.argmin(IForest(seed=0).score(views)) == 17


def off_manifold_pool(n: int = 30, odd: int = 11) -> list[DemoView]:
    """n demos along a common state path plus noise, one (at `odd`) on another path; same actions."""
    rng = np.random.default_rng(2)
    t = np.linspace(0, 1, 60)[:, None]
    common = np.hstack([t, t**2, np.sin(3 * t), np.zeros_like(t)])
    other = np.hstack([t, -(t**2), np.cos(3 * t), np.ones_like(t)])
    actions = rng.normal(size=(60, 2))
    return [
        DemoView((other if i == odd else common) + 0.02 * rng.normal(size=common.shape), actions)
        for i in range(n + 1)
    ]


@pytest.mark.parametrize("name", ["knn", "alignment"])
def test_state_off_manifold_demo_ranks_lowest_with_identical_actions(name: str) -> None:
    assert np.argmin(metric_named(name).score(off_manifold_pool(odd=11))) == 11


def test_knn_needs_two_demos_and_shrinks_k_for_small_pools() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        KNN().score(random_views(1, np.random.default_rng(0)))
    assert np.isfinite(KNN(k=5).score(random_views(3, np.random.default_rng(0)))).all()


def test_knn_excludes_self_even_among_many_duplicates() -> None:
    views = random_views(1, np.random.default_rng(3)) * 8 + random_views(4, np.random.default_rng(4))
    scores = KNN(k=3).score(views)
    # Each duplicate has 7 twins at distance 0, so its 3 nearest others are all at distance 0.
    assert np.allclose(scores[:8], 0.0, atol=1e-6)
    assert (scores[8:] < -1e-3).all()


def test_knn_distance_skips_self_and_averages_k_others() -> None:
    x = np.array([[0.0], [1.0], [3.0], [7.0]])
    assert np.allclose(mean_neighbour_distance(x, 1), [1.0, 1.0, 2.0, 4.0])
    assert np.allclose(mean_neighbour_distance(x, 2), [2.0, 1.5, 2.5, 5.0])


def test_ensemble_is_mean_of_member_ranks() -> None:
    views = random_views(12, np.random.default_rng(5))
    expected = (rank_normalise(Entropy().score(views)) + rank_normalise(Length().score(views))) / 2
    assert np.allclose(Ensemble(members=["entropy", "length"]).score(views), expected)
    assert np.allclose(rank_normalise(np.array([3.0, 1.0, 2.0, 2.0])), [1.0, 0.0, 0.5, 0.5])


@pytest.mark.parametrize("name", ANY_VIEWS)
def test_every_metric_scores_mixed_lengths_and_arbitrary_dims(name: str) -> None:
    rng = np.random.default_rng(6)
    views = random_views(8, rng, steps=100) + random_views(7, rng, steps=50)
    scores = metric_named(name, **FOR_RANDOM_VIEWS.get(name, {})).score(views)
    assert scores.shape == (15,) and np.isfinite(scores).all()


ORDER_CASES = [(name, FOR_RANDOM_VIEWS.get(name, {})) for name in ANY_VIEWS]
ORDER_CASES.append(("knn", {"max_reference": 40}))


@pytest.mark.parametrize(
    ("name", "params"),
    ORDER_CASES,
    ids=[f"{n}{'-subset' if 'max_reference' in p else ''}" for n, p in ORDER_CASES],
)
def test_scores_follow_the_views_when_the_pool_is_shuffled(name: str, params: dict) -> None:
    """Each metric is order-invariant by itself: above 256 demos an isolation forest subsamples rows,
    and above max_reference kNN searches a random subset; both must pick the same demos in any order."""
    rng = np.random.default_rng(7)
    views = random_views(150, rng, steps=60) + random_views(150, rng, steps=35)
    order = rng.permutation(len(views))
    metric = metric_named(name, **params)
    before, after = metric.score(views), metric.score([views[i] for i in order])
    assert np.allclose(before[order], after, rtol=1e-9, atol=1e-12)


def test_views_expose_no_labels() -> None:
    assert not [a for a in dir(DemoView) if "label" in a.lower() or "defect" in a.lower()]


def test_nan_scores_are_caught_naming_the_demo() -> None:
    class Broken:
        name = "broken"

        def score(self, views: list[DemoView]) -> np.ndarray:
            return np.array([0.0, np.nan, 1.0])

    views = random_views(3, np.random.default_rng(8))
    with pytest.raises(MetricError, match="broken.*demo-b"):
        checked_scores(Broken(), views, ["demo-a", "demo-b", "demo-c"])


def test_registry_rejects_unknown_names_and_bad_parameters() -> None:
    with pytest.raises(ValueError, match="valid names: alignment"):
        metric_named("oracle")
    with pytest.raises(ValueError, match=r"metric\.k=0 .*>= 1"):
        metric_named("knn", k=0)
    with pytest.raises(ValueError, match=r"metric\.rate_hz"):
        metric_named("smoothness", rate_hz=-1.0)
    with pytest.raises(ValueError, match=r"metric\.members"):
        metric_named("ensemble", members=["nope"])
    with pytest.raises(ValueError, match=r"metric\.members"):
        metric_named("ensemble", members=["demo_score"])  # it rolls policies out: not a view metric


def test_resample_interpolates_over_normalised_time() -> None:
    r = Ragged(np.array([[0.0], [10.0], [0.0], [2.0], [4.0], [7.0]]), np.array([2, 3, 1]))
    out = resample(r, 3)[..., 0]
    assert np.allclose(out, [[0.0, 5.0, 10.0], [0.0, 2.0, 4.0], [7.0, 7.0, 7.0]])


def test_differences_and_moments_stay_inside_each_demo() -> None:
    r = Ragged(np.array([[1.0], [3.0], [100.0], [0.0], [4.0]]), np.array([2, 1, 2]))
    d = differences(r)
    assert list(d.lengths) == [1, 0, 1] and np.allclose(d.data[:, 0], [2.0, 4.0])
    assert np.allclose(summary(r), [[2.0, 1.0, 1.0, 3.0], [100.0, 0.0, 100.0, 100.0], [2.0, 2.0, 0.0, 4.0]])
    assert np.allclose(summary(d), [[2.0, 0.0, 2.0, 2.0], [0.0, 0.0, 0.0, 0.0], [4.0, 0.0, 4.0, 4.0]])


def test_knn_reference_subset_keeps_ranking_and_excludes_self() -> None:
    x = np.random.default_rng(9).normal(size=(400, 3))
    x[7] += 6.0  # far from everyone
    exact = mean_neighbour_distance(x, 5)
    subset = mean_neighbour_distance(x, 5, np.arange(0, 400, 2))
    assert np.argmax(subset) == 7 and np.corrcoef(exact, subset)[0, 1] > 0.8
    # Brute force: row 0 is in the subset (skip itself), row 1 is not (keep the 5 nearest).
    ref = x[::2]
    for row, skip in ((0, 1), (1, 0)):
        nearest = np.sort(np.linalg.norm(ref - x[row], axis=1))[skip : skip + 5]
        assert subset[row] == pytest.approx(nearest.mean())


@pytest.mark.parametrize("name", ANY_VIEWS)
def test_chunked_feature_pipeline_gives_the_same_scores(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(10)
    views = random_views(6, rng, steps=30) + random_views(5, rng, steps=17)
    options = FOR_RANDOM_VIEWS.get(name, {})
    whole = metric_named(name, **options).score(views)
    monkeypatch.setattr(features, "CHUNK", 4)
    assert np.allclose(metric_named(name, **options).score(views), whole)


def test_pool_with_mixed_action_dims_is_rejected() -> None:
    rng = np.random.default_rng(11)
    views = random_views(3, rng, d_a=2) + random_views(3, rng, d_a=3)
    with pytest.raises(ValueError, match="same number of action columns"):
        Entropy().score(views)
