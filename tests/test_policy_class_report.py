"""The policy-class study's tables and verdict on synthetic sweeps whose answers are known."""

from __future__ import annotations

import numpy as np
import pandas as pd

from study.pipeline.config import default_choices, experiment_grid
from study.report import policy_class as pc
from study.report import robustness

SEEDS = range(10)
RATES = (0.0, 0.2, 0.4)
BC = default_choices()["policy"]


def sweep(bc_drop: float, gen_drop: float, gen_opens: bool, bc_sags: bool = True) -> pd.DataFrame:
    """No-curation jobs of both classes on early release and the clean anchor, as `load_results` gives
    them: BC loses `bc_drop` and the generative policy `gen_drop` points per unit of contamination; BC's
    carry command sags with the rate where `bc_sags`, and the generative policy's release signature
    rises with it where `gen_opens`."""
    rng = np.random.default_rng(0)
    rows = []
    for policy, drop in ((BC, bc_drop), (pc.GENERATIVE, gen_drop)):
        for level in RATES:
            for seed in SEEDS:
                sags = bc_sags and policy == BC
                opens = gen_opens and policy == pc.GENERATIVE
                row = {
                    "regime": "clean" if level == 0 else "early_release",
                    "metric": "none",
                    "seed": seed,
                    "stage": "full",
                    "success_large": 80.0 - drop * level + rng.normal(0, 1),
                    "carry_gripper_command": 0.95 - (0.3 * level if sags else 0.0) + rng.normal(0, 0.005),
                    "release_signature_share": 0.05 + (0.5 * level if opens else 0.0) + rng.normal(0, 0.005),
                    "release_region_command": 0.95 - (level if sags else 0.0) + rng.normal(0, 0.005),
                }
                parts = {}
                if policy != BC:
                    parts["policy"] = policy
                if level not in (0.0, 0.4):  # the regime files' own rates: no variant key
                    parts["regime.contamination"] = f"{level:g}"
                row["variant"] = ",".join(f"{k}={v}" for k, v in parts.items())
                rows.append(row | parts)
    # a job of another experiment that must be left out: a curated one
    rows.append(rows[-1] | {"metric": "knn"})
    return pd.DataFrame(rows)


def test_class_jobs_keep_both_classes_no_curation_and_read_the_rate() -> None:
    jobs = pc.class_jobs(sweep(50, 50, gen_opens=True))
    assert set(jobs["policy_class"]) == {BC, pc.GENERATIVE}
    assert set(jobs["metric"]) == {"none"}
    assert sorted(set(jobs["contamination"].round(2))) == list(RATES)
    assert len(jobs) == 2 * len(RATES) * len(SEEDS)


def test_each_class_gets_its_own_dose_curve_anchored_on_its_own_clean_jobs() -> None:
    dose = pc.class_dose(pc.class_jobs(sweep(bc_drop=50, gen_drop=0, gen_opens=False)), n_boot=300)
    at = dose.set_index(["policy_class", "contamination"])
    assert at.loc[(BC, 0.4), "change"] < -15 and at.loc[(BC, 0.4), "change_high"] < 0
    assert at.loc[(pc.GENERATIVE, 0.4), "change_low"] < 0 < at.loc[(pc.GENERATIVE, 0.4), "change_high"]
    assert at.loc[(BC, 0.0), "change"] == 0.0


def test_the_mechanism_table_reports_the_signature_in_percent_per_rate() -> None:
    table = pc.mechanism_table(pc.class_jobs(sweep(50, 50, gen_opens=True)), n_boot=300)
    gen = table[table["policy_class"] == pc.GENERATIVE].set_index("contamination")
    assert abs(gen.loc[0.4, "release_signature_share"] - 25.0) < 1.0  # 5% + 0.5 * 40%
    bc = table[table["policy_class"] == BC].set_index("contamination")
    assert bc.loc[0.4, "carry_gripper_command"] < bc.loc[0.0, "carry_gripper_command"] - 0.1
    assert (table["n_seeds"] == len(SEEDS)).all()


def test_the_verdict_follows_the_measures_not_the_class() -> None:
    sampled = " ".join(pc.averaging_verdict(pc.class_jobs(sweep(50, 10, gen_opens=True)), 0.4))
    assert "it averages" in sampled and "the rule's mark of a sampled mode" in sampled
    assert "loses less success" in sampled
    neither = " ".join(
        pc.averaging_verdict(pc.class_jobs(sweep(10, 50, gen_opens=False, bc_sags=False)), 0.4)
    )
    assert "it averages" not in neither and "sampled mode" not in neither
    assert "loses more success" in neither
    same = " ".join(pc.averaging_verdict(pc.class_jobs(sweep(30, 30, gen_opens=False)), 0.4))
    assert "loses as much success" in same


def test_one_class_alone_or_a_missing_rate_gives_no_verdict() -> None:
    jobs = pc.class_jobs(sweep(50, 10, gen_opens=True))
    alone = pc.averaging_verdict(jobs[jobs["policy_class"] == BC], 0.4)
    assert alone == ["Only one policy class has jobs in this sweep: run `make policy-class`."]
    assert "waits for them" in " ".join(pc.averaging_verdict(jobs, 0.3))


def test_the_missing_jobs_are_the_experiments_grid_less_what_finished() -> None:
    grid = experiment_grid(pc.EXPERIMENT)
    assert set(grid["policy"]) == {BC, pc.GENERATIVE} and set(grid["regime"]) == set(pc.CLASS_REGIMES)
    jobs = pc.class_jobs(sweep(50, 10, gen_opens=True))
    missing = pc.class_missing(jobs)
    per_class = len(grid["seed"]) * (1 + len(grid["regime"]) * len(grid["regime.contamination"]))
    finished = jobs[jobs["contamination"].isin([0.0, 0.2, 0.4])]  # rates of the grid the sweep holds
    assert len(missing) == 2 * per_class - len(finished)
    assert "job(s) of `conf/experiment/policy_class.yaml` missing" in pc.class_note(jobs, missing)


def test_the_claims_map_names_the_generative_column() -> None:
    assert robustness.instrument_names()[f"policy={pc.GENERATIVE}"] == pc.GENERATIVE


def test_a_sweep_with_only_the_clean_anchor_gives_empty_tables_not_errors() -> None:
    jobs = pc.class_jobs(sweep(50, 10, gen_opens=True))
    anchor = jobs[jobs["regime"] == "clean"]
    mechanism = pc.mechanism_table(anchor, n_boot=100)
    assert mechanism.empty and {"policy_class", "release_signature_share_high"} <= set(mechanism.columns)
    assert pc.class_dose(anchor.iloc[:0]).empty


def test_the_signature_per_demo_tells_a_threshold_from_a_proportional_release() -> None:
    """BC's signature jumps past the releasing demos' share; the generative one's stays below it."""
    rows = []
    for policy, shares in ((BC, (0.02, 0.66, 0.88)), (pc.GENERATIVE, (0.06, 0.17, 0.31))):
        for level, share in zip(RATES[1:] + (0.6,), shares, strict=False):
            for seed in SEEDS:
                rows.append(
                    {
                        "policy_class": policy,
                        "regime": "early_release",
                        "contamination": level,
                        "seed": seed,
                        "release_signature_share": share,
                        "carry_gripper_command": 0.9,
                    }
                )
    jobs = pd.DataFrame(rows)
    sentences = pc.signature_per_demo(pc.mechanism_table(jobs, n_boot=100))
    bc, gen = sentences
    assert bc.startswith("**behaviour cloning**") and "above 1 from 40%" in bc
    assert "below 1 at every rate" in gen


def test_the_release_region_reading_finds_where_the_command_crosses_the_threshold() -> None:
    mechanism = pc.mechanism_table(pc.class_jobs(sweep(50, 10, gen_opens=True)), n_boot=300)
    bc, gen = pc.release_region_reading(mechanism)
    # BC's band command is 0.95 - rate: 0.75 at 20% (on the threshold, not below it), 0.55 at 40%
    assert (
        bc.startswith("**behaviour cloning**")
        and f"below the release threshold ({pc.release_threshold():g})" in bc
    )
    assert "from 40%" in bc
    assert "not below the release threshold" in gen  # the generative policy keeps it closed


def test_jobs_saved_before_the_release_region_measure_leave_it_empty() -> None:
    older = sweep(50, 10, gen_opens=True).drop(columns="release_region_command")
    mechanism = pc.mechanism_table(pc.class_jobs(older), n_boot=100)
    assert mechanism["release_region_command"].isna().all()
    assert mechanism["release_signature_share"].notna().all()
    assert pc.release_region_reading(mechanism) == []
