"""Readings of the paper: the open choices as options, the reading config group, and the fit."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.checks import ConfigError
from study.data.defects import DefectParams, make_dataset
from study.fit import search as fit_search
from study.fit import shared as fit_shared
from study.fit import tables as fit_tables
from study.fit.space import ENSEMBLE_OPTIONS, METRIC_OPTIONS, POOL_OPTIONS
from study.fit.tables import MEMBERS, REGIMES, Tables, fast_auroc
from study.metrics import KNN, Alignment, Ensemble, Entropy, IForest, Length, Smoothness
from study.metrics.detection import auroc
from study.metrics.features import abs_action_summary
from study.metrics.smoothness import sparc
from study.pipeline.run import build_spec
from study.report import readings as report_readings
from study.report import reference
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed
from tests.conftest import STRUCTURAL, SUBTLE

# --- each open choice as an option -----------------------------------------------------------


def test_entropy_options_pick_columns_sign_and_normalisation(subtle_pool) -> None:
    views = subtle_pool.views()
    std = np.array([v.actions.std(axis=0) for v in views])
    assert np.allclose(Entropy().score(views), std.mean(axis=1))
    assert np.allclose(Entropy(action_columns=[0, 1, 2, 3, 4, 5]).score(views), std[:, :6].mean(axis=1))
    assert np.allclose(Entropy(sign=-1).score(views), -std.mean(axis=1))
    assert np.allclose(Entropy(normalise=True).score(views), (std / std.mean(axis=0)).mean(axis=1))
    with pytest.raises(ConfigError, match="metric.sign"):
        Entropy(sign=0)
    with pytest.raises(ValueError, match="out of range"):
        Entropy(action_columns=[9]).score(views)


def test_the_gripper_column_decides_entropys_structural_auroc(structural_pool) -> None:
    """The reason the option exists: the 0/1 gripper command swamps the translation deltas."""
    views, clean = structural_pool.views(), structural_pool.labels.is_clean(structural_pool.ids)
    with_gripper = auroc(Entropy().score(views), clean)
    without = auroc(Entropy(action_columns=[0, 1, 2, 3, 4, 5]).score(views), clean)
    assert with_gripper > 0.9 and abs(without - 0.5) < 0.2


def test_length_action_path_is_minus_the_summed_action_steps(subtle_pool) -> None:
    views = subtle_pool.views()
    expected = [-np.linalg.norm(np.diff(v.actions, axis=0), axis=1).sum() for v in views]
    assert np.allclose(Length(kind="action_path").score(views), expected)
    assert np.array_equal(Length().score(views), [v.length for v in views])


def test_smoothness_can_read_the_action_norm(subtle_pool) -> None:
    views = subtle_pool.views()[:5]
    got = Smoothness(signal="action_norm").score(views)
    assert np.allclose(got, [sparc(np.linalg.norm(v.actions, axis=1), 20.0) for v in views])
    assert not np.allclose(got, Smoothness().score(views))


def test_iforest_and_knn_feature_options(subtle_pool) -> None:
    views = subtle_pool.views()
    mags = np.abs(views[0].actions)
    row = np.concatenate([mags.mean(0), mags.std(0), mags.max(0), mags.min(0), np.sqrt((mags**2).mean(0))])
    assert np.allclose(abs_action_summary(views)[0], row)
    a = IForest(features="abs_action_summary", standardise=True, n_estimators=50).score(views)
    assert a.shape == (len(views),) and not np.allclose(a, IForest(n_estimators=50).score(views))
    for features in ("state_summary", "state_action_summary"):
        assert not np.allclose(KNN(features=features).score(views), KNN().score(views))
    with pytest.raises(ConfigError, match="metric.features"):
        KNN(features="bogus")


def test_alignment_cosine_of_mean_states(subtle_pool) -> None:
    views = subtle_pool.views()
    means = np.array([v.states.mean(axis=0) for v in views])
    ref = means.mean(axis=0)
    expected = means @ ref / (np.linalg.norm(means, axis=1) * np.linalg.norm(ref))
    assert np.allclose(Alignment(kind="mean_state_cosine").score(views), expected)


def test_ensemble_combinations_and_member_options(subtle_pool) -> None:
    views = subtle_pool.views()
    s, n, e = Smoothness().score(views), Length().score(views), Entropy(sign=-1).score(views)
    raw = Ensemble(
        members=["smoothness", "length", "entropy"],
        weights=[0.5, 0.3, 0.2],
        combine="weighted_raw",
        member_params={"entropy": {"sign": -1}},
    )
    assert np.allclose(raw.score(views), 0.5 * s + 0.3 * n + 0.2 * e)
    z = Ensemble(members=["smoothness", "length"], combine="zscore_mean").score(views)
    assert np.allclose(z, ((s - s.mean()) / s.std() + (n - n.mean()) / n.std()) / 2)
    with pytest.raises(ConfigError, match="member_params.entropy"):
        Ensemble(member_params={"entropy": {"bogus": 1}})
    with pytest.raises(ConfigError, match="metric.weights"):
        Ensemble(weights=[1.0])


def test_recorded_injection_corrupts_the_log_not_the_arm() -> None:
    """Closed loop: the arm executes the noisy action (rotation state deltas = actions). Recorded: it
    executes the clean one, so the logged noisy actions disagree with the states."""
    sim = SimConfig(gripper="rigid")
    regime = type(SUBTLE)("action_noise", ["action_noise"], 0.5)

    def mismatch(injection: str) -> float:
        pool = make_dataset(regime, DefectParams(injection=injection), NumpyTestbed(sim), 20, seed=1)
        noisy = [d for d in pool.demos if not pool.labels[d.demo_id].is_clean]
        return max(np.abs(np.diff(d.states[:, 3:6], axis=0) - d.actions[:-1, 3:6]).max() for d in noisy)

    assert mismatch("closed_loop") < 1e-9
    assert mismatch("recorded") > 1e-3


def test_a_release_pulse_opens_the_gripper_for_that_many_steps() -> None:
    pool = make_dataset(
        STRUCTURAL, DefectParams(release_steps=3), NumpyTestbed(SimConfig(gripper="rigid")), 30, seed=2
    )
    for demo in pool.demos:
        label = pool.labels[demo.demo_id]
        if label.is_clean:
            continue
        command = demo.actions[label.start :, 6]
        assert np.all(command[:3] == 0.0) and command[3] > 0.0


# --- the reading config group ----------------------------------------------------------------


def test_reading_ours_is_the_default_job(compose, tmp_path: Path) -> None:
    plain, ours = compose("metric=ensemble"), compose("metric=ensemble", "reading=ours")
    assert plain == ours and plain.reading.name == "ours" and not plain.reading.metrics
    spec = build_spec(plain, tmp_path)
    assert spec.variant == "" and spec.reading == "ours"
    assert spec.metric == Ensemble(seed=42)  # every option at today's value
    assert asdict(spec.defects) == asdict(DefectParams()) | {"truncation_keep": [0.45, 0.55]}


def test_a_reading_sets_its_metrics_options_and_names_the_folder(compose, tmp_path: Path) -> None:
    spec = build_spec(compose("metric=entropy", "reading=author_code"), tmp_path)
    assert spec.metric == Entropy(sign=-1) and spec.reading == "author_code"
    assert spec.variant == "reading=author_code"
    ens = build_spec(compose("metric=ensemble", "reading=author_code"), tmp_path).metric
    assert ens.combine == "weighted_raw" and ens.member_params["entropy"] == {"sign": -1}


def test_a_reading_naming_an_unknown_metric_is_rejected(compose, tmp_path: Path) -> None:
    cfg = compose("metric=knn", "+reading.metrics.bogus.k=3")
    with pytest.raises(ConfigError, match="bogus"):
        build_spec(cfg, tmp_path)


# --- the fit -----------------------------------------------------------------------------------


def _tables(rng: np.random.Generator) -> Tables:
    """Synthetic AUROC tables: every entry far from the paper, except where a test plants it."""
    shape = (len(POOL_OPTIONS), len(REGIMES), 2)
    member = {m: rng.uniform(0.0, 1.0, (shape[0], len(o), *shape[1:])) for m, o in METRIC_OPTIONS.items()}
    ens = rng.uniform(
        0, 1, (shape[0], *[len(METRIC_OPTIONS[m]) for m in MEMBERS], len(ENSEMBLE_OPTIONS), 2, 2)
    )
    return Tables(member, ens, (1000, 1001))


def _plant(tables: Tables, metric: str, pool: int, option: int, regime: str, value: float) -> None:
    tables.member[metric][pool, option, REGIMES.index(regime), :] = value


def test_the_search_finds_a_planted_reading_and_lists_conflicts_and_unreachable() -> None:
    tables = _tables(np.random.default_rng(0))
    for metric in METRIC_OPTIONS:  # first, push every member entry out of reach
        tables.member[metric][:] = 0.99
    tables.ensemble[:] = 0.99
    paper = reference.AUROC
    _plant(tables, "knn", 1, 4, "subtle", paper["subtle"]["knn"].mean)
    _plant(tables, "knn", 1, 4, "structural", paper["structural"]["knn"].mean)
    _plant(tables, "alignment", 2, 1, "structural", paper["structural"]["alignment"].mean)  # pool 2 only
    fit = fit_search.search(tables)
    assert fit.index["pool"] == 1 and fit.index["knn"] == 4
    within = fit.fitted.set_index(["regime", "metric"])["within"]
    assert within[("subtle", "knn")] and within[("structural", "knn")]
    pairs = set(zip(fit.conflicts["entry_a"], fit.conflicts["entry_b"], strict=True))
    assert ("subtle/knn", "structural/alignment") in pairs  # each reachable, never under one pool
    unreachable = set(zip(fit.unreachable["regime"], fit.unreachable["metric"], strict=True))
    assert ("subtle", "entropy") in unreachable and ("subtle", "knn") not in unreachable
    defects, metrics = fit.reading()
    assert defects == POOL_OPTIONS[1] and metrics["knn"] == METRIC_OPTIONS["knn"][4]


def test_the_fit_reads_no_downstream_number(monkeypatch) -> None:
    """The search's inputs are AUROC tables and Table I-II means: the success tables are never read."""

    class Forbidden(dict):
        def __getitem__(self, key):
            raise AssertionError("the fit read a downstream number")

        get = __getitem__

    monkeypatch.setattr(reference, "SUCCESS", Forbidden())
    monkeypatch.setattr(fit_search, "AUROC", reference.AUROC)
    assert set(Tables.__dataclass_fields__) == {"member", "ensemble", "seeds"}  # AUROC arrays and seeds only
    fit_search.search(_tables(np.random.default_rng(1)))


def test_fast_auroc_is_the_detection_auroc() -> None:
    rng = np.random.default_rng(3)
    scores, clean = np.round(rng.normal(size=200), 1), rng.random(200) < 0.6  # ties included
    assert fast_auroc(scores, clean) == pytest.approx(auroc(scores, clean), abs=1e-12)


def test_the_fit_cli_writes_a_reading_that_jobs_run_and_trains_nothing(
    compose, tmp_path: Path, monkeypatch
) -> None:
    """`python -m study.fit` at smoke scale: the fitted reading is a conf/reading file that composes,
    its held-out residuals are written for every reading, and no policy is ever trained."""
    import study.learn.batched as batched
    import study.pipeline.job as job
    from study.fit.__main__ import main

    def forbidden(*args, **kwargs):
        raise AssertionError("the fit trained a policy")

    monkeypatch.setattr(batched, "train_policies", forbidden)
    monkeypatch.setattr(job, "train_jobs", forbidden)
    # A smaller space keeps this to seconds: two pool options, the isolation forest as ours.
    monkeypatch.setitem(METRIC_OPTIONS, "iforest", METRIC_OPTIONS["iforest"][:1])
    monkeypatch.setattr(fit_tables, "POOL_OPTIONS", POOL_OPTIONS[:2])
    monkeypatch.setattr(fit_search, "POOL_OPTIONS", POOL_OPTIONS[:2])
    conf, out = tmp_path / "conf", tmp_path / "out"
    args = ["--scale", "smoke", "--fit-seeds", "1000", "--heldout-seeds", "0,1", "--name", "smoke_fit"]
    assert main([*args, "--outputs", str(out), "--conf-dir", str(conf)]) == 0
    reading = (conf / "reading" / "smoke_fit.yaml").read_text()
    assert reading.startswith("# @package _global_") and "FITTED" in reading and "fitted: true" in reading
    residuals = pd.read_csv(out / "fit" / "residuals.csv")
    assert set(residuals["reading"]) == {"ours", "author_code", "smoke_fit"}
    assert (residuals.groupby("reading").size() == 14).all() and (residuals["n_seeds"] == 2).all()
    assert "success" not in " ".join(pd.read_csv(out / "fit" / "heldout_aurocs.csv").columns)
    cfg = compose("reading=smoke_fit", f"hydra.searchpath=[file://{conf}]", "scale=smoke")
    assert cfg.reading.name == "smoke_fit" and cfg.reading.fitted


def test_fit_seeds_must_be_kept_apart_from_the_heldout_seeds(capsys) -> None:
    from study.fit.__main__ import main

    with pytest.raises(SystemExit):
        main(["--fit-seeds", "0,1", "--heldout-seeds", "1,2"])
    assert "share [1]" in capsys.readouterr().err


def test_a_fresh_process_composes_a_job_through_the_compose_api() -> None:
    """The fit composes outside `@hydra.main`, where Hydra has not scanned its plugins: the study's
    sweeper and launcher configs must still be found (`register` stores them)."""
    code = (
        "from study.pipeline.config import composed\n"
        "print(composed(['reading=author_code', 'metric=entropy']).reading.name)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and run.stdout.strip() == "author_code", run.stderr[-1500:]


def test_a_reading_shares_the_jobs_it_leaves_as_an_earlier_reading_has_them() -> None:
    # author_code sets metric options only: its oracle and none are ours's jobs, its entropy is its own
    sources = fit_shared.job_sources(("ours", "author_code"), ("oracle", "none", "entropy"))
    assert sources == {
        ("ours", "oracle"): "ours",
        ("ours", "none"): "ours",
        ("ours", "entropy"): "ours",
        ("author_code", "oracle"): "ours",
        ("author_code", "none"): "ours",
        ("author_code", "entropy"): "author_code",
    }
    assert fit_shared.sweeps(sources) == [
        (("ours",), ("oracle", "none")),
        (("ours", "author_code"), ("entropy",)),
    ]


def test_the_claims_map_counts_a_shared_job_for_every_reading_it_stands_for() -> None:
    results = pd.DataFrame(
        {
            "variant": ["", "", "reading=author_code"],
            "metric": ["oracle", "entropy", "entropy"],
            "regime": ["structural"] * 3,
            "seed": [0, 0, 0],
            "success": [0.9, 0.8, 0.1],
        }
    )
    sources = fit_shared.sources_table(
        {("author_code", "oracle"): "ours", ("author_code", "entropy"): "author_code"}
    )
    shared = report_readings.with_shared_jobs(results, sources)
    author = shared[shared["variant"] == "reading=author_code"].set_index("metric")["success"]
    assert author.to_dict() == {"entropy": 0.1, "oracle": 0.9}  # its own entropy, ours's oracle
    assert len(shared[shared["variant"] == ""]) == 2  # the source keeps its rows
    assert report_readings.with_shared_jobs(results, None) is results
