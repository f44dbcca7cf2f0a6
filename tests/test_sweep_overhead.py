"""What a sweep does once instead of once per job: composing, the variant baseline, loading a pool."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from hydra_plugins.study_batched_launcher import sweeper as sweeper_module
from hydra_plugins.study_batched_launcher.launcher import BatchedLauncher, Placement, job_groups
from study.pipeline import config, job
from study.pipeline import pools as pools_module
from study.pipeline.run import build_spec


@pytest.fixture
def composed(compose):
    """A smoke-scale job's config (`hydra=True`: with the `hydra` node)."""
    return lambda *overrides, hydra=False: compose("scale=smoke", *overrides, hydra=hydra)


@pytest.fixture
def composed_all(composed):
    """The configs of several smoke-scale jobs."""
    return lambda jobs: [composed(*overrides) for overrides in jobs]


class CountingLoader:
    def __init__(self) -> None:
        self.calls = 0

    def load_sweep_config(self, master_config, sweep_overrides):
        self.calls += 1


def _sweeper(launcher: object, config):
    # `config` is composed first: Hydra's plugin scan re-runs the plugin modules, so take the class after it
    sweeper, loader = sweeper_module.StudySweeper(max_batch_size=None), CountingLoader()
    sweeper.hydra_context = SimpleNamespace(config_loader=loader)
    sweeper.config, sweeper.launcher = config, launcher
    return sweeper, loader


def test_the_sweeper_leaves_composing_to_the_batched_launcher(composed) -> None:
    assert composed(hydra=True).hydra.sweeper._target_.endswith("StudySweeper")
    batch = [["metric=knn"], ["metric=none"]]
    batched, composes = _sweeper(BatchedLauncher(), composed())
    batched.validate_batch_is_legal(batch)
    assert composes.calls == 0  # the launcher composes every job of the batch before it runs any
    other, validates = _sweeper(SimpleNamespace(), composed())  # joblib, submitit: they compose in their jobs
    other.validate_batch_is_legal(batch)
    assert validates.calls == 2


def test_the_variant_baseline_is_composed_once_per_choices(monkeypatch, composed, composed_all) -> None:
    config._composed.cache_clear()
    config._baseline.cache_clear()
    config.default_choices()  # cached once per process (the first job's `composed()`): not a baseline
    calls = []
    compose_once = config.composed
    monkeypatch.setattr(config, "composed", lambda *a, **k: calls.append(a) or compose_once(*a, **k))
    configs = composed_all([["+severity=tremor_3", "stage=detect", f"seed={s}"] for s in (1, 2, 1)])
    names = [config.job_variant(c) for c in configs]
    assert len(calls) == 1  # the baseline of the three jobs' choices, composed once
    assert names[0] == names[1] == names[2] == {"stage": "detect", "defects.tremor_amplitude": "0.01"}
    interpolated = composed("metric=knn", "seed=5", "metric.seed=7")  # a seed unlike its baseline's
    assert config.job_variant(interpolated) == {"metric.seed": "7"}


def test_detect_jobs_are_grouped_by_pool_and_trained_jobs_by_learner(composed_all) -> None:
    detect_jobs = [
        [f"+severity=tremor_{level}", "stage=detect", f"metric={metric}", f"seed={seed}"]
        for seed in (0, 1)
        for level in (1, 3)
        for metric in ("knn", "length")
    ]
    configs = composed_all([*detect_jobs, *[[f"metric={m}", "seed=0"] for m in ("knn", "none")]])
    groups = job_groups([Placement.of(c) for c in configs], size=9, workers=2)
    detect = [g for g in groups if all(configs[i].stage == "detect" for i in g)]
    assert sorted(len(g) for g in detect) == [2, 2, 2, 2]  # one group per (level, seed) pool
    for group in detect:
        pools = {(configs[i].seed, configs[i].defects.tremor_amplitude) for i in group}
        assert len(pools) == 1 and {configs[i].metric.name for i in group} == {"knn", "length"}
    trained = [g for g in groups if g not in detect]
    assert sorted(len(g) for g in trained) == [1, 1]  # two workers: two stacks of one
    assert sorted(i for g in groups for i in g) == list(range(len(configs)))
    assert [configs[groups[k][0]].seed for k in range(len(groups))] == sorted(
        configs[g[0]].seed for g in groups
    )  # seed by seed


def test_a_process_builds_or_loads_a_pool_once_for_its_jobs(
    tmp_path: Path, monkeypatch, composed_all
) -> None:
    calls = []
    cached = pools_module.cached_dataset
    monkeypatch.setattr(pools_module, "cached_dataset", lambda *a: calls.append(a[1]) or cached(*a))
    pools_module._recent_pools.clear()
    jobs = [["stage=detect", f"metric={m}", f"paths.outputs={tmp_path}"] for m in ("knn", "length", "none")]
    *same, seed3 = composed_all([*jobs, ["stage=detect", "seed=3", f"paths.outputs={tmp_path}"]])
    specs = [build_spec(cfg, tmp_path / str(k)) for k, cfg in enumerate(same)]
    pools = [job.load_pool(spec) for spec in specs]
    assert len(calls) == 1 and pools[0] is pools[1] is pools[2]
    other = build_spec(seed3, tmp_path / "s3")
    assert job.load_pool(other) is not pools[0] and len(calls) == 2
    pools_module._recent_pools.clear()
    fresh = job.load_pool(specs[0])  # loaded from the cache file: the same demos as the one built
    assert fresh is not pools[0] and [d.demo_id for d in fresh.demos] == [d.demo_id for d in pools[0].demos]
    assert all((a.actions == b.actions).all() for a, b in zip(fresh.demos, pools[0].demos, strict=True))


@pytest.fixture(autouse=True)
def _clean_caches():
    yield
    pools_module._recent_pools.clear()
