"""The testbed study: the paper grid on the NumPy proxy beside MuJoCo's Fetch pick-and-place.

Which findings carry over from a NumPy proxy to a physics engine, where grasp, slip and drop come
from contact and friction? This module puts the two testbeds' paper grids side by side: detection
AUROC per (regime, metric) and success per (regime, condition), mean ± sd over seeds; checks the
Fetch instrument by the criteria the default one was chosen by (`study.validate.summary`: clean
success within MEAN_RANGE, between-seed sd at most SD_BAR at 10 seeds), on its clean-pool jobs
(`regime=clean metric=none`); and leaves the claims to the claims map, whose `fetch` column this
names. Computed from saved results; nothing here simulates or trains.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pandas as pd

from study.metrics import NO_CURATION, ORACLE
from study.pipeline.config import composed, default_choices, job_variant
from study.pipeline.variant import variant_name
from study.report.bootstrap import BOOT_SEED, N_BOOT, mean_ci
from study.report.claims import MIN_EFFECT
from study.report.results import paper_grid, reported_conditions, reported_detectors, success_column
from study.report.tables import fmt_mean_sd, summary
from study.validate.summary import MEAN_RANGE, SD_BAR, meets_bar

FETCH = "fetch"  # conf/testbed/fetch.yaml
EXPERIMENT = "fetch"  # conf/experiment/fetch.yaml: the grid and its clean-pool check (`make fetch`)
VALIDATION_SEEDS = 10  # the criteria's seed count
CLEAN = ("clean", "none")  # (regime, metric) of a job trained on N demos of an all-clean pool


@cache  # conf/ does not change under a running process; composing costs ~0.3 s
def fetch_variant() -> str:
    """The variant folder of `+experiment=fetch`'s jobs (the testbed and its evaluation size), computed
    as a job computes its own."""
    cfg = composed([f"+experiment={EXPERIMENT}"], hydra=True)
    return variant_name(job_variant(cfg, cfg.hydra.runtime.choices))


def testbed_jobs(results: pd.DataFrame) -> pd.DataFrame:
    """Jobs of the default variant and of `make fetch`'s, with a `testbed` column (the option).
    `results` is every variant (`load_results(..., variant=None)`)."""
    default = default_choices()["testbed"]
    variants = {"": default, fetch_variant(): FETCH}
    jobs = results[results["variant"].fillna("").isin(variants)]
    return jobs.assign(testbed=jobs["variant"].fillna("").map(variants)).reset_index(drop=True)


def side_by_side(jobs: pd.DataFrame, quantity: str, regime: str, digits: int = 3) -> pd.DataFrame:
    """One row per metric (AUROC) or condition (success) of `regime`: each testbed's mean ± sd over
    seeds, its seed count, and Fetch minus NumPy."""
    grid = paper_grid(jobs)
    names = reported_detectors(grid) if quantity == "auroc" else reported_conditions(grid)
    testbeds = list(dict.fromkeys([default_choices()["testbed"], FETCH]))
    stats = {t: summary(grid[grid["testbed"] == t], quantity) for t in testbeds}
    rows = []
    for name in names:
        row: dict[str, object] = {"metric": name}
        means = {}
        for testbed, table in stats.items():
            hit = table[(table["regime"] == regime) & (table["metric"] == name)]
            mean, sd, n = (
                (hit["mean"].iloc[0], hit["sd"].iloc[0], hit["n"].iloc[0]) if len(hit) else (np.nan,) * 3
            )
            means[testbed] = mean
            row |= {testbed: fmt_mean_sd(mean, sd, digits), f"{testbed} seeds": 0 if np.isnan(n) else int(n)}
        first, second = (means[t] for t in testbeds)
        row[f"{FETCH} − {testbeds[0]}"] = (
            f"{second - first:+.{digits}f}" if np.isfinite(second - first) else "—"
        )
        rows.append(row)
    return pd.DataFrame(rows).set_index("metric")


def instrument_check(jobs: pd.DataFrame) -> pd.DataFrame:
    """Per testbed: clean-pool success (large evaluation) over seeds, its between-seed and binomial sd,
    and whether it meets the criteria; fewer than VALIDATION_SEEDS seeds is 'inconclusive'."""
    rows = []
    low, high = MEAN_RANGE
    for testbed, part in jobs.groupby("testbed", sort=False):
        clean = part[(part["regime"] == CLEAN[0]) & (part["metric"] == CLEAN[1])]
        column = success_column(clean)
        values = clean[column].dropna()
        if values.empty:
            continue
        p = values.mean() / 100.0
        n_eval = (
            float(clean["n_eval_large"].mean())
            if column == "success_large"
            else float(clean["n_rollouts"].mean())
        )
        sd = float(values.std(ddof=1)) if len(values) > 1 else np.nan
        if len(values) < VALIDATION_SEEDS:
            verdict = f"inconclusive: {len(values)} of {VALIDATION_SEEDS} seeds"
        elif meets_bar(
            pd.DataFrame({"success": [values.mean()], "sd_seeds": [sd], "condition": ["clean"]})
        ).iloc[0]:
            verdict = "meets the criteria"  # the default instrument's own test (study.validate.summary)
        else:
            verdict = f"fails (needs success in [{low:g}, {high:g}]% and sd <= {SD_BAR:g})"
        rows.append(
            {
                "testbed": testbed,
                "success": float(values.mean()),
                "sd_seeds": sd,
                "sd_binomial": 100.0 * float(np.sqrt(p * (1 - p) / n_eval)),
                "seeds": len(values),
                "verdict": verdict,
            }
        )
    return pd.DataFrame(rows, columns=["testbed", "success", "sd_seeds", "sd_binomial", "seeds", "verdict"])


def oracle_gap(jobs: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Per (testbed, regime): oracle minus no-curation success in points, paired by seed, with its 95%
    bootstrap CI: the harm a regime's defects do that removing them undoes."""
    grid = paper_grid(jobs)
    column = success_column(grid)
    rows = []
    for (testbed, regime), part in grid.groupby(["testbed", "regime"], sort=False):
        wide = part.pivot_table(index="seed", columns="metric", values=column, aggfunc="mean")
        if ORACLE not in wide or NO_CURATION not in wide:
            continue
        gap = (wide[ORACLE] - wide[NO_CURATION]).dropna().to_numpy()
        mean, low, high = mean_ci(gap, n_boot, seed)
        rows.append(
            {
                "testbed": testbed,
                "regime": regime,
                "gap": mean,
                "ci_low": low,
                "ci_high": high,
                "seeds": len(gap),
            }
        )
    return pd.DataFrame(rows, columns=["testbed", "regime", "gap", "ci_low", "ci_high", "seeds"])


def gap_sentences(gaps: pd.DataFrame) -> list[str]:
    """Per regime, whether each testbed's defects harm the policy: a clear gap (the CI above
    MIN_EFFECT points), none (the CI below it), or not resolved."""
    out = []
    for regime, part in gaps.groupby("regime", sort=False):
        said = []
        for row in part.itertuples(index=False):
            if row.ci_low > MIN_EFFECT:
                verdict = "a clear harm"
            elif row.ci_high < MIN_EFFECT:
                verdict = f"no harm over {MIN_EFFECT:g} points"
            else:
                verdict = "a harm not resolved from the threshold"
            said.append(
                f"{row.testbed} {row.gap:+.1f} points [{row.ci_low:+.1f}, {row.ci_high:+.1f}], {verdict}"
            )
        out.append(f"**{regime}**, oracle minus no curation: " + "; ".join(said) + ".")
    return out


def testbed_note(jobs: pd.DataFrame) -> str:
    """How many paper-grid jobs each testbed has, and what to run for the missing ones."""
    grid = paper_grid(jobs)
    counts = grid.groupby("testbed").size()
    if FETCH not in counts:
        checked = int(((jobs["testbed"] == FETCH) & (jobs["regime"] == CLEAN[0])).sum())
        head = (
            "**No Fetch jobs** in this sweep"
            if not checked
            else f"**No Fetch paper-grid jobs** ({checked} of its clean-pool check)"
        )
        return (
            f"{head}: run `make fetch` (its clean-pool check and the paper grid under `testbed=fetch`); "
            "the tables below show the NumPy testbed alone."
        )
    seeds = {
        t: sorted(int(s) for s in grid.loc[grid["testbed"] == t, "seed"].dropna().unique())
        for t in counts.index
    }
    return (
        "Paper-grid jobs per testbed: "
        + "; ".join(f"{t} {n} (seeds {seeds[t]})" for t, n in counts.items())
        + "."
    )
