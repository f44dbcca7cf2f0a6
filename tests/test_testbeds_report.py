"""The testbed study's tables on synthetic grids whose answers are known."""

from __future__ import annotations

import numpy as np
import pandas as pd

from study.metrics import PAPER_CONDITIONS
from study.report import robustness
from study.report import testbeds as tb
from study.report.results import REGIMES


def grid(
    variant: str, seeds: range, auroc: float, success: float, clean: float, clean_sd: float
) -> list[dict]:
    """A paper grid (every metric at `auroc`, every condition at `success`) and its clean-pool jobs
    (`clean` ± `clean_sd` between seeds, on 100 evaluation episodes) under one variant."""
    rng = np.random.default_rng(len(variant))
    rows = [
        {"regime": r, "metric": m, "seed": s, "variant": variant, "auroc": auroc, "success": success}
        for r in REGIMES
        for m in PAPER_CONDITIONS
        for s in seeds
    ]
    if len(seeds) < 2:
        return rows
    draws = rng.normal(0.0, 1.0, len(seeds))
    draws = clean + clean_sd * (draws - draws.mean()) / draws.std(ddof=1)  # exactly mean clean, sd clean_sd
    rows += [
        {
            "regime": "clean",
            "metric": "none",
            "seed": s,
            "variant": variant,
            "success_large": v,
            "n_eval_large": 100,
        }
        for s, v in zip(seeds, draws, strict=True)
    ]
    return rows


def jobs(fetch_seeds: range = range(10), fetch_sd: float = 3.0, fetch_clean: float = 70.0) -> pd.DataFrame:
    rows = grid("", range(10), 0.8, 60.0, 88.0, 2.0)
    rows += grid(tb.fetch_variant(), fetch_seeds, 0.6, 40.0, fetch_clean, fetch_sd)
    rows += grid("policy.lr=0.001", range(3), 0.1, 1.0, 10.0, 1.0)  # another variant: left out
    return tb.testbed_jobs(pd.DataFrame(rows))


def test_the_fetch_jobs_are_the_experiments_variant_beside_the_default() -> None:
    assert tb.fetch_variant().startswith("testbed=fetch")
    table = jobs()
    assert set(table["testbed"]) == {"numpy", "fetch"}
    assert robustness.instrument_names()[tb.fetch_variant()] == tb.FETCH


def test_side_by_side_puts_each_testbeds_mean_and_the_difference() -> None:
    table = tb.side_by_side(jobs(), "auroc", "structural")
    knn = table.loc["knn"]
    assert knn["numpy"] == "0.800 ± 0.000" and knn["fetch"] == "0.600 ± 0.000"
    assert knn["fetch − numpy"] == "-0.200" and knn["fetch seeds"] == 10
    success = tb.side_by_side(jobs(fetch_seeds=range(0)), "success", "subtle", digits=1)
    assert (success["fetch"] == "—").all() and (success["fetch − numpy"] == "—").all()


def test_the_instrument_check_applies_the_default_testbeds_criteria() -> None:
    check = jobs().pipe(tb.instrument_check).set_index("testbed")
    assert check.loc["numpy", "verdict"] == "meets the criteria"
    assert abs(check.loc["fetch", "sd_seeds"] - 3.0) < 1e-9
    assert abs(check.loc["fetch", "sd_binomial"] - 100 * np.sqrt(0.7 * 0.3 / 100)) < 1e-9
    wide = jobs(fetch_sd=8.0).pipe(tb.instrument_check).set_index("testbed")
    assert wide.loc["fetch", "verdict"].startswith("fails")
    ceiling = jobs(fetch_clean=95.0).pipe(tb.instrument_check).set_index("testbed")
    assert ceiling.loc["fetch", "verdict"].startswith("fails")
    few = jobs(fetch_seeds=range(3)).pipe(tb.instrument_check).set_index("testbed")
    assert few.loc["fetch", "verdict"] == "inconclusive: 3 of 10 seeds"


def test_the_note_says_what_to_run_without_fetch_jobs() -> None:
    assert tb.testbed_note(jobs(fetch_seeds=range(0))).startswith(
        "**No Fetch jobs** in this sweep: run `make fetch`"
    )
    only_check = jobs()
    only_check = only_check[(only_check["testbed"] != "fetch") | (only_check["regime"] == "clean")]
    assert tb.testbed_note(only_check).startswith("**No Fetch paper-grid jobs** (10 of its clean-pool check)")
    assert "fetch 180" in tb.testbed_note(jobs())


def test_the_oracle_gap_is_paired_by_seed_per_testbed_and_says_where_the_defects_harm() -> None:
    rows = jobs()
    oracle = rows["metric"] == "oracle"
    harmed = oracle & (rows["testbed"] == "numpy") & (rows["regime"] == "structural")
    rows.loc[harmed, "success"] = 90.0 + rows.loc[harmed, "seed"]  # none stays at 60: a gap of 30..39
    gaps = tb.oracle_gap(rows, n_boot=300).set_index(["testbed", "regime"])
    assert gaps.loc[("numpy", "structural"), "gap"] == 34.5
    assert gaps.loc[("fetch", "structural"), "gap"] == 0.0 and gaps["seeds"].eq(10).all()
    structural = next(s for s in tb.gap_sentences(gaps.reset_index()) if s.startswith("**structural**"))
    assert "numpy +34.5 points" in structural and "a clear harm" in structural
    assert "fetch +0.0 points [+0.0, +0.0], no harm over 5 points" in structural
