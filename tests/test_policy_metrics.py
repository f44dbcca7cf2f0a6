"""Policy-aware metrics: detection, order invariance, determinism, bad input, label wall."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.special import digamma

from study.checks import ConfigError
from study.data.defects import DefectParams
from study.data.demos import Dataset, DemoView, LabelTable
from study.learn.curation import CurationConfig
from study.learn.policy import PolicyConfig
from study.metrics import (
    DETECTORS,
    FAMILIES,
    METRICS,
    PAPER_CONDITIONS,
    PAPER_DETECTORS,
    POLICY_AWARE_METRICS,
    EnvHandle,
    MetricError,
    auroc,
    family,
    family_of,
    learned,
    metric_named,
    with_env,
)
from study.metrics.deminf import ksg_per_sample, pca_embedding
from study.metrics.demo_score import DemoScore
from study.pipeline import job as job_module
from study.pipeline.config import ScaleConfig, experiment_grid
from study.pipeline.job import JobSpec, run_job
from study.pipeline.run import main
from study.recording import RerunConfig
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

from .conftest import STRUCTURAL, run_main

pytestmark = pytest.mark.usefixtures("one_torch_thread")
POLICY_AWARE = sorted(POLICY_AWARE_METRICS)
VIEW_ONLY = [m for m in POLICY_AWARE if m != "demo_score"]
# The metrics that fit models of their own (a `training` block): read off their classes.
LEARNED = [m for m in POLICY_AWARE if "training" in {f.name for f in dataclasses.fields(METRICS[m])}]
FAST = {"epochs": 5.0}  # metric.training: these tests need the behaviour, not the paper-scale fit
HANDLE = EnvHandle.for_job(NumpyTestbed(SimConfig()), 3)


def fast(name: str, training: dict | None = None, **params: object):
    """The metric with a short training budget (deminf has none), handed the simulator if it needs it."""
    extra = {} if name == "deminf" else {"training": FAST | (training or {})}
    return with_env(metric_named(name, **(extra | params)), HANDLE)


def separable_pool(n: int = 30, steps: int = 40, seed: int = 0) -> tuple[list[DemoView], np.ndarray]:
    """Clean demos act by one smooth law of their state; a third act with heavy noise on top."""
    rng = np.random.default_rng(seed)
    views, clean = [], np.ones(n, dtype=bool)
    clean[rng.permutation(n)[: n // 3]] = False
    for i in range(n):
        states = rng.normal(size=(1, 3)) + np.cumsum(0.1 * rng.normal(size=(steps, 3)), axis=0)
        actions = np.column_stack([np.sin(states[:, 0]), states[:, 1] * states[:, 2]])
        if not clean[i]:
            actions = actions + rng.normal(scale=1.0, size=actions.shape)
        views.append(DemoView(states, actions))
    return views, clean


def sim_views(pool: Dataset, n: int) -> list[DemoView]:
    return pool.views()[:n]


# ---------------------------------------------------------------- registry


def test_the_policy_aware_family_is_registered_beside_the_papers_seven() -> None:
    assert FAMILIES == ("action-only", "state-aware", "policy-aware", "structural-aware")
    assert family("policy-aware") == tuple(POLICY_AWARE_METRICS) and len(POLICY_AWARE_METRICS) == 4
    assert family("structural-aware") == ("gripper_timing",)
    assert len(PAPER_DETECTORS) == 7
    assert DETECTORS == (*PAPER_DETECTORS, *family("policy-aware"), *family("structural-aware"))
    assert {family_of(m) for m in PAPER_DETECTORS} == {"action-only", "state-aware"}
    assert family_of("oracle") == family_of("none") == "reference"


def test_the_paper_experiment_is_unchanged_and_the_new_one_runs_the_same_seeds() -> None:
    paper, policy = experiment_grid("paper"), experiment_grid("policy_aware")
    assert paper["metric"] == list(PAPER_CONDITIONS)
    assert policy["metric"] == [*family("policy-aware"), "oracle", "none"]
    assert policy["regime"] == paper["regime"] and policy["seed"] == paper["seed"]


# ---------------------------------------------------------------- detection


@pytest.mark.parametrize("name", VIEW_ONLY)
def test_noisy_actions_are_detected_on_a_clearly_separable_pool(name: str) -> None:
    views, clean = separable_pool()
    # Not 1.0 for policy_disagreement: the ensemble also disagrees where the noisy demos' rows are,
    # and compatibility forgives (scores 1) the steps it finds novel.
    assert auroc(fast(name).score(views), clean) > 0.85


def test_demo_score_detects_early_release_from_its_own_rollouts(structural_pool: Dataset) -> None:
    scores = DemoScore(seed=3, env=HANDLE).score(structural_pool.views())
    assert auroc(scores, structural_pool.labels.is_clean(structural_pool.ids)) > 0.9


def test_ksg_recovers_the_mutual_information_of_a_correlated_gaussian() -> None:
    rng = np.random.default_rng(0)
    rho, n, k = 0.9, 3000, 5
    x = rng.normal(size=(n, 1))
    y = rho * x + np.sqrt(1 - rho**2) * rng.normal(size=(n, 1))
    # Per-sample values omit KSG's constants psi(k) + psi(N); their mean plus those is I(X; Y).
    estimate = ksg_per_sample(x, y, [k]).mean() + digamma(k) + digamma(n)
    assert estimate == pytest.approx(-0.5 * np.log(1 - rho**2), abs=0.05)
    independent = ksg_per_sample(x, rng.normal(size=(n, 1)), [k]).mean() + digamma(k) + digamma(n)
    assert abs(independent) < 0.05


def test_pca_embedding_is_whitened_and_sign_fixed() -> None:
    data = np.random.default_rng(1).normal(size=(500, 6)) @ np.diag([5.0, 3.0, 2.0, 1.0, 0.5, 0.1])
    z = pca_embedding(data, 3)
    assert z.shape == (500, 3)
    assert np.allclose(z.std(axis=0), 1.0) and np.allclose(np.corrcoef(z.T), np.eye(3), atol=1e-8)
    # Sign fixed by the data, not by the SVD's whim: reversing the rows reverses the embedding.
    assert np.allclose(pca_embedding(data[::-1], 3), z[::-1])


# ---------------------------------------------------------------- invariance and determinism


def shuffled_scores(metric, views: list[DemoView], seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    order = np.random.default_rng(seed).permutation(len(views))
    return metric.score(views)[order], metric.score([views[i] for i in order])


@pytest.mark.parametrize("name", VIEW_ONLY)
def test_shuffling_the_views_permutes_the_scores_exactly(name: str) -> None:
    views, _ = separable_pool(n=20, steps=30, seed=2)
    before, after = shuffled_scores(fast(name), views)
    np.testing.assert_array_equal(before, after)


def test_demo_score_is_order_invariant_on_a_simulated_pool(structural_pool: Dataset) -> None:
    before, after = shuffled_scores(fast("demo_score", n_rollouts=20), sim_views(structural_pool, 40))
    assert np.ptp(before) > 0  # the rollouts had both outcomes: a real classifier, not a constant
    np.testing.assert_array_equal(before, after)


def test_identical_demos_get_identical_scores() -> None:
    views, _ = separable_pool(n=12, steps=30, seed=3)
    views = views + [views[4]] * 3
    for name in VIEW_ONLY:
        scores = fast(name, **({} if name == "deminf" else {"folds": 3} if name == "bc_loss" else {})).score(
            views
        )
        assert np.all(scores[-3:] == scores[4]), name


@pytest.mark.parametrize("name", POLICY_AWARE)
def test_same_seed_same_scores_other_seed_other_scores(name: str, structural_pool: Dataset) -> None:
    views = sim_views(structural_pool, 40)
    extra = {"n_rollouts": 20} if name == "demo_score" else {}
    a = fast(name, seed=5, **extra).score(views)
    b = fast(name, seed=5, **extra).score(views)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, fast(name, seed=6, **extra).score(views))


def test_the_global_torch_generator_is_left_alone() -> None:
    import torch

    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    fast("bc_loss").score(separable_pool(n=10, steps=20)[0])
    assert torch.equal(torch.rand(3), expected)


# ---------------------------------------------------------------- bad input


def test_a_pool_smaller_than_the_folds_or_the_ensemble_names_the_key() -> None:
    views, _ = separable_pool(n=4, steps=20)
    with pytest.raises(MetricError, match=r"bc_loss.*metric\.folds=5"):
        fast("bc_loss").score(views)
    with pytest.raises(MetricError, match=r"policy_disagreement.*metric\.members"):
        fast("policy_disagreement").score([views[0]] * 3)
    with pytest.raises(MetricError, match=r"deminf.*metric\.ks"):
        metric_named("deminf").score([DemoView(np.zeros((3, 2)), np.zeros((3, 1)))])


@pytest.mark.parametrize("name", LEARNED)
def test_diverging_models_name_the_learning_rate(name: str, structural_pool: Dataset) -> None:
    views = sim_views(structural_pool, 30)
    extra = {"n_rollouts": 20} if name == "demo_score" else {}
    with pytest.raises(MetricError, match=rf"{name}.*diverge.*metric\.training\.lr"):
        fast(name, training={"lr": 1e30}, **extra).score(views)


@pytest.mark.parametrize(
    ("name", "key", "value"),
    [
        ("demo_score", "n_rollouts", 0),
        ("bc_loss", "folds", 1),
        ("policy_disagreement", "members", 1),
        ("policy_disagreement", "novelty_quantile", 0.0),
        ("deminf", "embedding", "autoencoder"),
        ("bc_loss", "training.lr", -1.0),
        ("bc_loss", "training.epochs", 0.0),
        ("demo_score", "training.hidden", 0),
    ],
)
def test_bad_parameters_are_rejected_naming_the_key(name: str, key: str, value: object) -> None:
    group, _, field = key.rpartition(".")
    with pytest.raises(ConfigError, match=rf"metric\.{key}="):
        metric_named(name, **({group: {field: value}} if group else {key: value}))


def test_the_learned_metrics_share_one_training_config() -> None:
    """One `metric.training` block (conf/metric/training/default.yaml) in each learned metric's YAML,
    at the values of each class's own defaults; demo_score's classifier sets three of them."""
    from study.pipeline.config import composed

    training = {m: composed([f"metric={m}"]).metric.training for m in ("bc_loss", "policy_disagreement")}
    assert training["bc_loss"] == training["policy_disagreement"]
    assert learned.Training(**training["bc_loss"]) == learned.Training()
    assert metric_named("bc_loss").training == metric_named("policy_disagreement").training
    classifier = composed(["metric=demo_score"]).metric.training
    assert learned.Training(**classifier) == metric_named("demo_score").training
    differ = {k for k in training["bc_loss"] if training["bc_loss"][k] != classifier[k]}
    assert differ == {"hidden", "epochs", "weight_decay"}
    # Some fields from Python set those fields of the metric's own defaults.
    assert metric_named("demo_score", training={"lr": 0.01}).training == learned.Training(
        hidden=64, epochs=5.0, lr=0.01, weight_decay=0.01
    )
    with pytest.raises(ConfigError, match=r"metric\.training\.lrr is not a training option"):
        metric_named("bc_loss", training={"lrr": 0.01})


def _spec(tmp_path: Path, metric, pool_size: int = 12, n_train: int = 4) -> JobSpec:
    return JobSpec(
        regime=STRUCTURAL,
        metric_name=metric.name,
        metric=metric,
        seed=3,
        sim=SimConfig(),
        defects=DefectParams(),
        policy=PolicyConfig(steps=20),
        scale=ScaleConfig(name="smoke", pool_size=pool_size, n_train=n_train, n_rollouts=4),
        curation=CurationConfig(),
        rerun=RerunConfig(mode="off"),
        out_dir=tmp_path / "job",
        cache_dir=tmp_path / "cache",
        config_hash="test",
    )


def test_a_failing_metric_leaves_the_job_folder_unwritten(tmp_path: Path) -> None:
    with pytest.raises(MetricError, match=r"metric\.training\.lr"):
        run_job(_spec(tmp_path, metric_named("bc_loss", training={"lr": 1e30, "epochs": 5.0})))
    assert not (tmp_path / "job").exists()


def test_a_pool_smaller_than_the_folds_is_refused_with_the_config(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"metric\.folds=20"):  # before any pool is built
        _spec(tmp_path, metric_named("bc_loss", folds=20))
    assert not (tmp_path / "job").exists()


def test_a_zero_rollout_budget_fails_on_the_command_line_and_leaves_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = (
        "metric=demo_score",
        "metric.n_rollouts=0",
        "scale=smoke",
        "rerun=off",
        f"paths.outputs={tmp_path}",
    )
    done = run_main(main, *args, capture=capsys)  # the CLI's arguments, in this process: refused before work
    assert done.returncode != 0
    assert "metric.n_rollouts=0" in done.stderr
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").rglob("*.json"))


# ---------------------------------------------------------------- the label wall


def test_the_env_handle_carries_the_simulator_and_a_seed_only() -> None:
    assert [f.name for f in dataclasses.fields(EnvHandle)] == ["testbed", "seed"]
    assert HANDLE.seed != 3  # derived from the job seed, not equal to it: it cannot rebuild the pool
    assert (
        EnvHandle.for_job(NumpyTestbed(SimConfig()), 3)
        == HANDLE
        != EnvHandle.for_job(NumpyTestbed(SimConfig()), 4)
    )


def test_only_metrics_that_declare_it_get_the_simulator() -> None:
    knn = metric_named("knn")
    assert with_env(knn, HANDLE) is knn
    assert not any(getattr(cls, "needs_env", False) for n, cls in METRICS.items() if n != "demo_score")
    with pytest.raises(MetricError, match="demo_score.*simulator"):
        metric_named("demo_score").score(separable_pool(n=5)[0])


def test_demo_score_rejects_views_not_recorded_in_the_simulator() -> None:
    with pytest.raises(MetricError, match="states have 3 columns"):
        fast("demo_score").score(separable_pool(n=5)[0])


def test_the_jobs_scores_do_not_move_when_the_labels_are_shuffled(tmp_path: Path) -> None:
    spec = _spec(tmp_path, metric_named("demo_score", n_rollouts=20, seed=3), pool_size=40, n_train=12)
    pool = job_module.load_pool(spec)
    ids = pool.ids
    moved = np.random.default_rng(0).permutation(ids)
    relabelled = {i: pool.labels[j] for i, j in zip(ids, moved, strict=True)}
    lying = Dataset(pool.demos, LabelTable(relabelled))
    assert lying.labels.defects(ids) != pool.labels.defects(ids)
    np.testing.assert_array_equal(job_module.score_pool(spec, pool), job_module.score_pool(spec, lying))


def test_step_rows_are_in_content_order_whatever_the_view_order() -> None:
    views, _ = separable_pool(n=6, steps=10)
    order, _ = learned.content_order(views)
    rev = views[::-1]
    rev_order, _ = learned.content_order(rev)
    a, b = learned.step_rows(views, order), learned.step_rows(rev, rev_order)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.owner, len(views) - 1 - b.owner)


def test_every_metric_is_timed_by_the_bench() -> None:
    from study.bench.metrics import bench

    table = bench(sizes=(8,), policy_aware_sizes=(12,))
    assert sorted(table["metric"]) == sorted(METRICS)
    assert (table["seconds"] > 0).all()
    assert set(table.loc[table["metric"].isin(POLICY_AWARE), "n_demos"]) == {12}
