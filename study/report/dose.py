"""The dose-response study's tables: success without curation (and the oracle's) against the share of
defective demos, per injector and the subtle mix, with the onset of harm.

Computed from a sweep's saved results with the same seed bootstrap as the paper's tables
(`study.report.bootstrap`); nothing here simulates or trains.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from study.data.defects import INJECTORS, PAPER_CONTAMINATION
from study.metrics import NO_CURATION, ORACLE
from study.pipeline.config import experiment_grid
from study.pipeline.variant import variant_keys
from study.report.bootstrap import BOOT_SEED, N_BOOT, mean_ci, paired_change
from study.report.claims import MIN_SEEDS
from study.report.results import success_column

# Each injector alone, then the subtle mix. The structural regime is early_release alone, so the
# dose sweep does not run it twice: its curve is early_release's (the pools are the same).
DOSE_REGIMES: tuple[str, ...] = (*INJECTORS, "subtle")
SAME_CURVE = {"structural": "early_release"}
DOSE_CONDITIONS = (NO_CURATION, ORACLE)
ANCHOR = "clean"  # conf/regime/clean.yaml: the contamination-0 pool every curve starts from
# conf/regime/any_defect.yaml: the oracle trains on a pool's clean demos, the same whichever injector
# spoils the rest, so its curve is swept once per rate on this regime (`make dose`) and read for all.
ORACLE_POOL = "any_defect"
DEFAULT_CONTAMINATION = PAPER_CONTAMINATION  # what a regime file sets; the dose sweep varies it


def dose_missing(dose: pd.DataFrame) -> pd.DataFrame:
    """(regime, metric, contamination, seed) of `make dose` (`+experiment=dose`, its clean anchor and the
    oracle's curve on `ORACLE_POOL`) that has no finished job."""
    grid = experiment_grid("dose")
    have = set(
        zip(
            dose["regime"],
            dose["metric"],
            contamination_of(dose).round(6),
            dose["seed"].astype(int),
            strict=True,
        )
    )
    rates = grid["regime.contamination"]
    wanted = [(ANCHOR, m, 0.0, int(s)) for s in grid["seed"] for m in DOSE_CONDITIONS]
    wanted += [
        (r, m, round(float(c), 6), int(s))
        for s in grid["seed"]
        for m in grid["metric"]
        for r in grid["regime"]
        for c in rates
    ]
    wanted += [(ORACLE_POOL, ORACLE, round(float(c), 6), int(s)) for s in grid["seed"] for c in rates]
    rows = [w for w in wanted if w not in have]
    return pd.DataFrame(rows, columns=["regime", "metric", "contamination", "seed"])


def _full(results: pd.DataFrame) -> pd.Series:
    return results["stage"].fillna("full") == "full" if "stage" in results else pd.Series(True, results.index)


def dose_results(results: pd.DataFrame) -> pd.DataFrame:
    """The dose sweep's jobs in a table of every variant (`load_results(..., variant=None)`): full
    jobs varying at most the contamination, of `none` on a dose regime, of `oracle` on `ORACLE_POOL`,
    and of both on the clean anchor."""
    pure = results["variant"].fillna("").map(lambda v: variant_keys(v) <= {"regime.contamination"})
    regime, metric = results["regime"], results["metric"]
    wanted = (regime.isin(DOSE_REGIMES) & (metric == NO_CURATION)) | (
        (regime == ORACLE_POOL) & (metric == ORACLE)
    )
    wanted |= (regime == ANCHOR) & metric.isin(DOSE_CONDITIONS)
    return results[pure & wanted & _full(results)].reset_index(drop=True)


def contamination_of(results: pd.DataFrame) -> pd.Series:
    """Each row's contamination: its variant's `regime.contamination`, else what its regime file sets
    (0 for the clean anchor, 0.4 for every other regime)."""
    default = pd.Series(DEFAULT_CONTAMINATION, index=results.index, dtype=float)
    default[results["regime"] == ANCHOR] = 0.0
    if "regime.contamination" not in results:
        return default
    return pd.to_numeric(results["regime.contamination"], errors="coerce").fillna(default)


def dose_table(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Success (mean, 95% CI over seeds) per (regime, condition, contamination), and the paired change
    against the same condition's uncontaminated pool (contamination 0) of the same seed. The clean
    anchor's jobs (regime `clean`) are every curve's contamination 0, for the conditions it has."""
    column = success_column(results)
    data = results.assign(contamination=contamination_of(results))
    anchor = data[data["regime"] == ANCHOR]
    present = set(data["regime"]) - {ANCHOR}
    regimes = [r for r in DOSE_REGIMES if r in present] + sorted(present - set(DOSE_REGIMES))
    rows = []
    for regime in regimes:
        own = data[data["regime"] == regime]
        curve = pd.concat([own, anchor[anchor["metric"].isin(set(own["metric"]))].assign(regime=regime)])
        for metric, part in curve.groupby("metric"):
            wide = part.pivot_table(index="seed", columns="contamination", values=column, aggfunc="mean")
            rows += _curve_rows(regime, str(metric), wide, n_boot, seed)
    columns = ["regime", "metric", "contamination", "success", "ci_low", "ci_high", "n_seeds"]
    table = pd.DataFrame(rows, columns=[*columns, "change", "change_low", "change_high"])
    order = {r: k for k, r in enumerate(regimes)}
    table = table.sort_values(
        ["regime", "metric", "contamination"], key=lambda c: c.map(order) if c.name == "regime" else c
    )
    return table.reset_index(drop=True)


def _curve_rows(regime: str, metric: str, wide: pd.DataFrame, n_boot: int, seed: int) -> list[dict]:
    """One row per contamination of a (seed x contamination) success table."""
    rows = []
    for level in wide.columns:
        values = wide[level].dropna().to_numpy()
        mean, lo, hi = mean_ci(values, n_boot, seed)
        row = {"regime": regime, "metric": metric, "contamination": float(level), "success": mean}
        row |= {"ci_low": lo, "ci_high": hi, "n_seeds": len(values)}
        if 0.0 in wide.columns:
            change, c_lo, c_hi = paired_change(wide, level, n_boot, seed)
            row |= {"change": change, "change_low": c_lo, "change_high": c_hi}
        rows.append(row)
    return rows


def onset_of_harm(dose: pd.DataFrame, metric: str = NO_CURATION) -> pd.DataFrame:
    """Per regime, the lowest contamination from which on success is clearly below the clean pool's:
    the 95% CI of the paired change (same seeds, contamination c minus 0) lies wholly below 0 at it
    and at every higher contamination tested."""
    rows = []
    for regime in [r for r in DOSE_REGIMES if r in set(dose["regime"])]:
        part = dose[(dose["regime"] == regime) & (dose["metric"] == metric) & (dose["contamination"] > 0)]
        tested = sorted(part["contamination"])
        harmed = part.set_index("contamination")["change_high"] < 0
        # "from c on": clearly harmful at c and at every higher rate tested, so one noisy rate is no onset
        onsets = [c for c in tested if harmed[harmed.index >= c].all()]
        onset = float(onsets[0]) if onsets else np.nan
        if not tested:
            text = "not measured (no contaminated pools)"
        elif part["n_seeds"].min() < MIN_SEEDS:
            onset, text = np.nan, f"inconclusive: fewer than {MIN_SEEDS} seeds at some contamination"
        elif np.isnan(onset):
            text = f"no clear harm up to contamination {max(tested):g}"
        else:
            w = part.loc[part["contamination"].idxmax()]
            text = (
                f"hurts from contamination {onset:g} on (at {w['contamination']:g}: "
                f"{w['change']:+.1f} points, CI [{w['change_low']:+.1f}, {w['change_high']:+.1f}])"
            )
        rows.append({"regime": regime, "onset": onset, "verdict": text})
    return pd.DataFrame(rows, columns=["regime", "onset", "verdict"])


def dose_note(jobs: pd.DataFrame, missing: pd.DataFrame) -> str:
    """What the dose sweep holds and what it lacks, in one paragraph."""
    if jobs.empty:
        return "**No dose jobs** in this sweep: run `make dose` (`+experiment=dose` and its clean anchor)."
    seeds = sorted(int(s) for s in jobs["seed"].dropna().unique())
    head = f"{len(jobs)} dose jobs finished, seeds {seeds}."
    if missing.empty:
        return head + " The dose grid of `conf/experiment/dose.yaml` is complete."
    by_regime = missing.groupby("regime").size()
    listed = ", ".join(f"{r} {n}" for r, n in by_regime.items())
    return (
        head
        + f" **{len(missing)} job(s) of `conf/experiment/dose.yaml` missing** ({listed});"
        + " the page reports what is there."
    )


def dose_sentences(dose: pd.DataFrame) -> list[str]:
    """Per curve: no curation from the clean pool to the highest contamination, and the oracle beside it
    (its own curve on `ORACLE_POOL`, or the regime's where a sweep ran the oracle per regime)."""
    sentences = []
    oracle = dose[(dose["regime"] == ORACLE_POOL) & (dose["metric"] == ORACLE)]
    for regime in dict.fromkeys(dose["regime"]):
        part = dose[(dose["regime"] == regime) & (dose["contamination"] > 0)]
        if ORACLE not in set(part["metric"]):
            part = pd.concat([part, oracle[oracle["contamination"] > 0]])
        ends = {m: p.loc[p["contamination"].idxmax()] for m, p in part.groupby("metric")}
        if NO_CURATION not in ends:
            continue
        none = ends[NO_CURATION]
        text = (
            f"**{regime}**: without curation, {none['success'] - none['change']:.1f}% on the clean pool, "
            f"{none['success']:.1f}% at contamination {none['contamination']:g} ({_change(none)})"
        )
        if ORACLE in ends:
            text += f"; the oracle, on the clean demos of the same pools: {_change(ends[ORACLE])}"
        same = [k for k, v in SAME_CURVE.items() if v == regime]
        sentences.append(text + (f". This is also the {same[0]} regime's curve." if same else "."))
    return sentences


def _change(row: pd.Series) -> str:
    return f"{row['change']:+.1f} points, CI [{row['change_low']:+.1f}, {row['change_high']:+.1f}]"
