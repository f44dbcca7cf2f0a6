"""The robustness study's tables on synthetic sweeps whose answers are known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from study.data.defects import INJECTORS
from study.pipeline.config import experiment_grid
from study.pipeline.variant import variant_keys
from study.report import dose as dose_study
from study.report import robustness
from study.report import severity as severity_study
from tests.test_report import synthetic

SEEDS = range(10)


def dose_sweep(drop_from: float) -> pd.DataFrame:
    """`none` loses 30 points from contamination `drop_from` on (per-seed noise of 2 points)."""
    rng = np.random.default_rng(0)
    rows = []
    for level in (0.0, 0.1, 0.2, 0.4, 0.6):
        for seed in SEEDS:
            hurt = 30.0 if level >= drop_from else 0.0
            for metric, loss in (("none", hurt), ("oracle", 0.0)):
                success = 70.0 - loss + rng.normal(0, 2)
                row = {"regime": "tremor", "metric": metric, "seed": seed, "success": success, "variant": ""}
                if level != dose_study.DEFAULT_CONTAMINATION:
                    row["regime.contamination"] = f"{level:g}"
                rows.append(row)
    return pd.DataFrame(rows)


def test_dose_table_pairs_each_seed_with_its_clean_pool() -> None:
    dose = dose_study.dose_table(dose_sweep(0.2), n_boot=300)
    none = dose[dose["metric"] == "none"].set_index("contamination")
    assert none.loc[0.0, "change"] == 0.0
    assert none.loc[0.6, "change"] < -25 and none.loc[0.6, "change_high"] < 0
    assert none.loc[0.1, "change_low"] < 0 < none.loc[0.1, "change_high"]
    assert (none["n_seeds"] == 10).all()


def test_onset_of_harm_is_the_first_clearly_harmful_rate() -> None:
    onset = dose_study.onset_of_harm(dose_study.dose_table(dose_sweep(0.2), n_boot=300))
    assert onset.set_index("regime").loc["tremor", "onset"] == 0.2
    harmless = dose_study.onset_of_harm(dose_study.dose_table(dose_sweep(9.0), n_boot=300))
    assert (
        np.isnan(harmless["onset"].iloc[0])
        and "no clear harm up to contamination 0.6" in harmless["verdict"].iloc[0]
    )


def test_severity_table_reads_the_varied_parameter_and_the_default_level() -> None:
    rows = []
    for level, auroc in (("-0.02", 0.55), (None, 0.8), ("0.11", 0.95)):
        for seed in SEEDS:
            row = {
                "regime": "early_release",
                "metric": "entropy",
                "seed": seed,
                "auroc": auroc,
                "variant": "",
            }
            if level is not None:
                row["defects.release_x"] = level
            rows.append(row)
    table = severity_study.severity_table(pd.DataFrame(rows), n_boot=200).set_index("level")
    assert set(table.index) == {"-0.02", "0.05", "0.11"}  # 0.05: the default of defects.release_x
    assert table.loc["0.05", "auroc"] == 0.8 and table.loc["0.11", "ci_low"] == pytest.approx(0.95)
    assert (table["parameter"] == "defects.release_x").all()


def test_claims_map_judges_each_full_grid_variant_on_its_own() -> None:
    base = synthetic().assign(success=lambda d: 100 * d["success_rate"], variant="")
    other = base.assign(variant="policy=mlp")
    other.loc[(other["regime"] == "subtle") & (other["metric"] == "iforest"), "auroc"] = 0.3  # C1 fails
    partial = base[base["metric"] == "none"].assign(variant="regime.contamination=0.2")
    table = robustness.claims_map(pd.concat([base, other, partial]), n_boot=200)
    assert list(table.columns) == ["default", "policy=mlp"], "a dose variant is not a paper grid"
    assert len(table) == 10
    assert table.loc["C1", "policy=mlp"].startswith("no") and not table.loc["C1", "default"].startswith("no")
    assert table.loc["C10", "default"].endswith("(3 seeds)")


def test_a_detect_stage_job_scores_and_stops(tmp_path) -> None:
    from study.pipeline import layout
    from study.pipeline.result import JobResult
    from tests.conftest import cli

    done = cli(
        "study.run",
        "metric=knn",
        "regime=structural",
        "stage=detect",
        "scale=smoke",
        f"paths.outputs={tmp_path}",
    )
    assert done.returncode == 0, done.stderr
    folder = layout.job_dir(tmp_path, "smoke", "structural", "knn", 42, "stage=detect")
    result = JobResult.load(folder / layout.RESULT)
    assert result.auroc is not None and result.success_rate is None and result.train_seconds == 0
    assert (folder / layout.SCORES).exists() and not (folder / layout.POLICY).exists()


def test_the_severity_sweep_composes_five_levels_of_each_injector() -> None:
    from study.pipeline.config import CONF

    levels = sorted(p.stem for p in (CONF / "severity").glob("*.yaml"))
    assert len(levels) == 25
    assert {name.rsplit("_", 1)[0] for name in levels} == set(INJECTORS)
    grid = experiment_grid("severity")  # `+severity: glob(*)` expanded over the group's options
    assert grid["severity"] == levels and grid["seed"] == [str(s) for s in range(10)]


def test_an_experiment_grid_is_hydras_expansion_of_its_sweep() -> None:
    grid = experiment_grid("dose")
    assert grid["seed"] == [str(s) for s in range(10)]  # range(0,10)
    assert grid["regime.contamination"] == ["0.05", "0.1", "0.2", "0.3", "0.4", "0.6"]
    assert grid["metric"] == ["none"]  # a single value, no sweep
    assert experiment_grid("robustness")["instrument"] == ["default", "paper_literal"]  # `+` dropped


def _row(regime: str, metric: str, seed: int, success: float, variant: str = "", **values: str) -> dict:
    return {"regime": regime, "metric": metric, "seed": seed, "success": success, "variant": variant} | values


def test_the_clean_anchor_is_contamination_0_of_every_curve() -> None:
    rows = [_row("clean", m, s, 80.0 + s % 2) for m in ("none", "oracle") for s in SEEDS]
    rows += [
        _row("tremor", "none", s, 60.0, "regime.contamination=0.2", **{"regime.contamination": "0.2"})
        for s in SEEDS
    ]
    rows += [_row("early_release", "none", s, 10.0) for s in SEEDS]  # 0.4: the regime file's rate, no variant
    dose = dose_study.dose_table(pd.DataFrame(rows), n_boot=200).set_index(
        ["regime", "metric", "contamination"]
    )
    assert "clean" not in dose.index.get_level_values("regime")
    assert dose.loc[("tremor", "none", 0.0), "success"] == pytest.approx(80.5)
    assert dose.loc[("tremor", "none", 0.2), "change"] == pytest.approx(-20.5)
    assert dose.loc[("early_release", "none", 0.4), "change"] == pytest.approx(-70.5)
    sentences = dose_study.dose_sentences(dose.reset_index())
    assert any(s.startswith("**early_release**") and "structural" in s for s in sentences)


def test_dose_results_keep_only_the_dose_grid_and_count_what_is_missing() -> None:
    rows = [_row("clean", m, s, 80.0) for m in ("none", "oracle") for s in SEEDS]
    rows += [
        _row("tremor", "knn", 0, 50.0),  # a curation metric: not a dose condition
        _row("tremor", "none", 0, 50.0, "sim=default,policy=mlp"),  # another instrument
        _row("tremor", "none", 0, 50.0, "stage=detect", stage="detect"),  # a severity job
        _row("tremor", "none", 0, 50.0, "regime.contamination=0.1", **{"regime.contamination": "0.1"}),
    ]
    jobs = dose_study.dose_results(pd.DataFrame(rows))
    assert len(jobs) == 21 and set(jobs["metric"]) == {"none", "oracle"}
    missing = dose_study.dose_missing(jobs)
    grid = experiment_grid("dose")
    rates, seeds = len(grid["regime.contamination"]), len(grid["seed"])
    # no curation on every regime and rate, the oracle once per rate, both on the clean anchor
    expected = seeds * (len(grid["regime"]) * rates + rates + 2)
    assert expected == 440
    assert len(missing) == expected - 21
    assert not (
        (missing["regime"] == "tremor")
        & (missing["contamination"] == 0.1)
        & (missing["seed"] == 0)
        & (missing["metric"] == "none")
    ).any()
    assert f"{expected - 21} job(s) of `conf/experiment/dose.yaml` missing" in dose_study.dose_note(
        jobs, missing
    )


def _severity(metric: str, levels: dict[str | None, float]) -> list[dict]:
    rows = []
    for level, auroc in levels.items():
        for seed in SEEDS:
            row = {"regime": "early_release", "metric": metric, "seed": seed, "auroc": auroc + 0.001 * seed}
            rows.append(row | ({"defects.release_x": level} if level is not None else {}))
    return rows


def test_severity_verdicts_say_which_solid_detector_holds_up_and_where_one_breaks() -> None:
    rows = _severity("entropy", {"0.0": 0.97, None: 0.99, "0.1": 0.98})
    rows += _severity("knn", {"0.0": 0.6, None: 0.95, "0.1": 0.96})
    rows += _severity("length", {"0.0": 0.5, None: 0.55, "0.1": 0.5})
    table = severity_study.severity_table(pd.DataFrame(rows).assign(variant=""), n_boot=200)
    (sentence,) = severity_study.severity_verdicts(table)
    assert "Entropy holds up" in sentence or "entropy holds up" in sentence.lower()
    assert "does not (AUROC 0.60" in sentence and "defects.release_x=0.0" in sentence
    assert "ength" not in sentence.split("solid at the default")[1]  # length was never solid


def test_variant_keys_and_instrument_names() -> None:
    assert variant_keys("regime.contamination=0.1,defects.truncation_keep=[0.3,0.4],stage=detect") == {
        "regime.contamination",
        "defects.truncation_keep",
        "stage",
    }
    assert variant_keys("") == set()
    names = robustness.instrument_names()
    assert names[""] == "default" and names["sim=compliant,policy=mlp"] == "paper_literal"


def test_severity_verdicts_fall_back_to_the_level_nearest_an_unswept_default() -> None:
    rows = _severity("entropy", {"-0.02": 0.97, "0.04": 0.99, "0.11": 0.5})  # the default 0.05 is not swept
    table = severity_study.severity_table(pd.DataFrame(rows).assign(variant=""), n_boot=200)
    (sentence,) = severity_study.severity_verdicts(table)
    assert "defects.release_x=0.04, the level nearest the default 0.05" in sentence
    assert "does not (AUROC 0.50" in sentence and "defects.release_x=0.11" in sentence


def test_one_clearly_lower_rate_among_harmless_ones_is_no_onset() -> None:
    rows = [_row("clean", "none", s, 80.0 + s % 3) for s in SEEDS]
    for level, loss in ((0.1, 5.0), (0.2, 0.0), (0.4, 0.0)):  # lower at 0.1 only
        extra = {"regime.contamination": f"{level:g}"}
        rows += [
            _row("tremor", "none", s, 80.0 + s % 3 - loss, f"regime.contamination={level:g}", **extra)
            for s in SEEDS
        ]
    onset = dose_study.onset_of_harm(dose_study.dose_table(pd.DataFrame(rows), n_boot=200)).set_index(
        "regime"
    )
    assert np.isnan(onset.loc["tremor", "onset"]) and "no clear harm" in onset.loc["tremor", "verdict"]


def test_the_oracle_is_one_curve_per_rate_read_beside_every_injector() -> None:
    rows = [_row("clean", m, s, 80.0) for m in ("none", "oracle") for s in SEEDS]
    for level, success in ((0.2, 78.0), (0.6, 74.0)):
        extra = {"regime.contamination": f"{level:g}"}
        variant = f"regime.contamination={level:g}"
        rows += [_row(dose_study.ORACLE_POOL, "oracle", s, success, variant, **extra) for s in SEEDS]
        for regime in ("tremor", "detour"):
            rows += [_row(regime, "none", s, success - 30 * level, variant, **extra) for s in SEEDS]
    stale = [_row("tremor", "oracle", s, 10.0, "regime.contamination=0.2") for s in SEEDS]  # per regime
    jobs = dose_study.dose_results(pd.DataFrame(rows + stale))
    assert not ((jobs["regime"] == "tremor") & (jobs["metric"] == "oracle")).any()
    dose = dose_study.dose_table(jobs, n_boot=200)
    assert set(dose.loc[dose["regime"] == "tremor", "metric"]) == {"none"}
    oracle = dose[dose["regime"] == dose_study.ORACLE_POOL].set_index("contamination")
    assert set(oracle["metric"]) == {"oracle"} and list(oracle.index) == [0.0, 0.2, 0.6]
    assert oracle.loc[0.6, "change"] == pytest.approx(-6.0)  # paired with the anchor's oracle jobs
    assert dose_study.onset_of_harm(dose)["regime"].tolist() == ["tremor", "detour"]
    sentences = dose_study.dose_sentences(dose)
    assert len(sentences) == 2 and all("the oracle, on the clean demos" in s for s in sentences)
    assert all("-6.0 points" in s for s in sentences)
    missing = dose_study.dose_missing(jobs)
    assert not ((missing["regime"] == dose_study.ORACLE_POOL) & (missing["contamination"] == 0.2)).any()
    assert ((missing["regime"] == dose_study.ORACLE_POOL) & (missing["contamination"] == 0.1)).sum() == 10


def test_the_clean_demos_of_a_pool_are_the_same_whichever_injector_spoils_it(compose, tmp_path) -> None:
    """Why the oracle's curve is run once per rate: its training set is the same for every regime."""
    from study.pipeline.job import prepare_job
    from study.pipeline.run import build_spec

    regimes = [*dose_study.DOSE_REGIMES, dose_study.ORACLE_POOL]
    common = ["regime.contamination=0.3", "metric=oracle", "scale=smoke", "stage=detect", "seed=4"]
    configs = [compose(f"regime={r}", *common, f"paths.outputs={tmp_path}") for r in regimes]
    trained = []
    for regime, cfg in zip(regimes, configs, strict=True):
        job = prepare_job(build_spec(cfg, tmp_path / regime))
        trained.append(job.curated.dataset.by_id(job.curated.train_ids))
    reference = trained[-1]
    for regime, demos in zip(regimes, trained, strict=True):
        assert [d.demo_id for d in demos] == [d.demo_id for d in reference], regime
        for a, b in zip(demos, reference, strict=True):
            assert (a.observations == b.observations).all() and (a.actions == b.actions).all(), regime
