"""The robustness study's tables: dose-response, severity sweeps and the claims map across variants.

Each is computed from a sweep's saved results with the same seed bootstrap as the
paper's tables (`study.report.bootstrap`); nothing here simulates or trains.
"""

from __future__ import annotations

import re
from dataclasses import asdict

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from study.data.defects import INJECTORS, DefectParams
from study.metrics import DETECTORS, LABELS, NO_CURATION, ORACLE, PAPER_CONDITIONS, PAPER_DETECTORS
from study.pipeline.variant import CONF, NAMED, variant_name
from study.report.bootstrap import BOOT_SEED, N_BOOT, ci
from study.report.claims import MIN_SEEDS
from study.report.readings import with_shared_jobs
from study.report.results import REGIMES, paper_grid
from study.report.verdicts import check_claims

# Each injector alone, then the subtle mix. The structural regime is early_release alone, so the
# dose sweep does not run it twice: its curve is early_release's (the pools are the same).
DOSE_REGIMES: tuple[str, ...] = (*INJECTORS, "subtle")
SAME_CURVE = {"structural": "early_release"}
DOSE_CONDITIONS = (NO_CURATION, ORACLE)
ANCHOR = "clean"  # conf/regime/clean.yaml: the contamination-0 pool every curve starts from
# conf/regime/any_defect.yaml: the oracle trains on a pool's clean demos, the same whichever injector
# spoils the rest, so its curve is swept once per rate on this regime (`make dose`) and read for all.
ORACLE_POOL = "any_defect"
DEFAULT_CONTAMINATION = 0.4  # what a regime file sets; the dose sweep varies it
DEFAULT_VARIANT = "default"  # how the claims map names the default testbed and learner
SOLID = 0.9  # a detector "holds up" over a severity sweep if its AUROC CI stays above this everywhere


def variant_keys(variant: str) -> set[str]:
    """The keys a job's variant names: 'regime.contamination=0.1,stage=detect' -> both; a list value
    ('defects.truncation_keep=[0.3,0.4]') keeps its commas."""
    return {part.split("=", 1)[0] for part in re.split(r",(?![^\[]*\])", variant) if part}


def experiment_params(name: str) -> dict[str, list[str]]:
    """The values `conf/experiment/<name>.yaml` sweeps, per key: 'a,b' and 'range(0,10)' expanded,
    so a page counts its missing jobs against the experiment as written, not a copy of it."""
    params = OmegaConf.load(CONF / "experiment" / f"{name}.yaml").hydra.sweeper.params
    grid = {}
    for key, value in params.items():
        text = str(value)
        if found := re.fullmatch(r"range\((\d+),\s*(\d+)\)", text):
            grid[str(key).lstrip("+")] = [str(v) for v in range(int(found[1]), int(found[2]))]
        else:
            grid[str(key).lstrip("+")] = [v.strip() for v in text.split(",")]
    return grid


def dose_missing(dose: pd.DataFrame) -> pd.DataFrame:
    """(regime, metric, contamination, seed) of `make dose` (`+experiment=dose`, its clean anchor and the
    oracle's curve on `ORACLE_POOL`) that has no finished job."""
    grid = experiment_params("dose")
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


def severity_results(results: pd.DataFrame) -> pd.DataFrame:
    """The severity sweep's jobs: detect-stage jobs of one injector alone, varying only `defects.*`."""

    def pure(variant: str) -> bool:
        return all(k == "stage" or k.startswith("defects.") for k in variant_keys(variant))

    detect = results["stage"].fillna("full") == "detect" if "stage" in results else False
    keep = results["variant"].fillna("").map(pure) & detect & results["regime"].isin(INJECTORS)
    return results[keep].reset_index(drop=True)


def success_column(results: pd.DataFrame) -> str:
    """The large evaluation set's success in percent where the sweep has it, else the protocol's 50."""
    for column in ("success_large", "success"):
        if column in results and results[column].notna().any():
            return column
    return "success"


def _bootstrap_mean(values: np.ndarray, n_boot: int, seed: int) -> tuple[float, float, float]:
    """Mean and percentile CI over seeds (rows); NaN-free input."""
    if len(values) == 0:
        return np.nan, np.nan, np.nan
    idx = np.random.default_rng(seed).integers(0, len(values), size=(n_boot, len(values)))
    return float(values.mean()), *ci(values[idx].mean(axis=1))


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
        mean, lo, hi = _bootstrap_mean(values, n_boot, seed)
        row = {"regime": regime, "metric": metric, "contamination": float(level), "success": mean}
        row |= {"ci_low": lo, "ci_high": hi, "n_seeds": len(values)}
        if 0.0 in wide.columns:
            paired = (wide[level] - wide[0.0]).dropna().to_numpy()
            change, c_lo, c_hi = _bootstrap_mean(paired, n_boot, seed)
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


def severity_parameter(results: pd.DataFrame, regime: str) -> str | None:
    """The `defects.*` key a severity sweep varied for this regime (a variant column), if any."""
    part = results[results["regime"] == regime]
    varied = [c for c in part.columns if c.startswith("defects.") and part[c].notna().any()]
    return varied[0] if len(varied) == 1 else None


def _level(values: pd.Series, key: str) -> pd.Series:
    """A severity level as text; jobs at the default value carry none in their variant."""
    default = asdict(DefectParams())[key.removeprefix("defects.")]
    text = "[" + ",".join(f"{v:g}" for v in default) + "]" if isinstance(default, tuple) else f"{default:g}"
    return values.fillna(text).astype(str)


def severity_table(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Detection AUROC (mean, 95% CI over seeds) per (injector, severity level, metric)."""
    rows = []
    for regime in [r for r in INJECTORS if r in set(results["regime"])]:
        key = severity_parameter(results, regime)
        if key is None:
            continue
        part = results[results["regime"] == regime].assign(level=lambda d, k=key: _level(d[k], k))
        for (level, metric), cell in part.groupby(["level", "metric"]):
            if metric not in DETECTORS:
                continue
            values = pd.to_numeric(cell["auroc"], errors="coerce").dropna().to_numpy()
            mean, lo, hi = _bootstrap_mean(values, n_boot, seed)
            rows.append(
                {
                    "regime": regime,
                    "parameter": key,
                    "level": level,
                    "metric": metric,
                    "label": LABELS[metric],
                    "auroc": mean,
                    "ci_low": lo,
                    "ci_high": hi,
                    "n_seeds": len(values),
                }
            )
    columns = ["regime", "parameter", "level", "metric", "label", "auroc", "ci_low", "ci_high", "n_seeds"]
    return pd.DataFrame(rows, columns=columns)


def level_order(level: str) -> float:
    """A severity level's sort key: its (first) number."""
    found = re.search(r"-?\d+(\.\d+)?(e-?\d+)?", level)
    return float(found.group()) if found else np.inf


def default_level(key: str) -> str:
    """The text of a `defects.*` parameter's default, as `severity_table` labels it."""
    return str(_level(pd.Series([None], dtype=object), key).iloc[0])


def severity_note(jobs: pd.DataFrame) -> str:
    """How many of `+experiment=severity`'s jobs the sweep holds, per injector."""
    grid = experiment_params("severity")
    levels = sorted(p.stem for p in (CONF / "severity").glob("*.yaml"))
    per_level = len(grid["metric"]) * len(grid["seed"])
    expected = {r: per_level * sum(name.rsplit("_", 1)[0] == r for name in levels) for r in INJECTORS}
    if jobs.empty:
        return "**No severity jobs** in this sweep: run `make severity` (`+experiment=severity`)."
    have = jobs.groupby("regime").size()
    counts = ", ".join(f"{r} {int(have.get(r, 0))}/{n}" for r, n in expected.items())
    total, done = sum(expected.values()), int(have.sum())
    state = "complete" if done >= total else f"**{total - done} missing**; the page reports what is there"
    seeds = sorted(int(s) for s in jobs["seed"].dropna().unique())
    return f"{done} of {total} severity jobs finished ({counts}; seeds {seeds}): {state}."


def severity_verdicts(table: pd.DataFrame) -> list[str]:
    """Per injector: which metrics detect it solidly (CI above SOLID) at the default severity (or the
    swept level nearest it), and whether each still does at every level; from `severity_table`."""
    sentences = []
    for regime in [r for r in INJECTORS if r in set(table["regime"])]:
        part = table[table["regime"] == regime]
        key = str(part["parameter"].iloc[0])
        levels = sorted(set(part["level"]), key=level_order)
        reference = min(levels, key=lambda v: abs(level_order(v) - level_order(default_level(key))))
        at_ref = part[part["level"] == reference].set_index("metric")
        span = f"{key} from {levels[0]} to {levels[-1]} ({len(levels)} levels)"
        where = f"the default {key}={reference}"
        if reference != default_level(key):
            where = f"{key}={reference}, the level nearest the default {default_level(key)}"
        solid = [m for m in PAPER_DETECTORS if m in at_ref.index and at_ref.loc[m, "ci_low"] > SOLID]
        if not solid:
            best = at_ref["auroc"].idxmax() if len(at_ref) else None
            text = f"no metric's AUROC CI lies above {SOLID:g} at {where}"
            if best is not None:
                text += f" (the best: {LABELS[best]}, {at_ref.loc[best, 'auroc']:.3f})"
            sentences.append(f"**{regime}** ({span}): {text}.")
            continue
        parts = []
        for metric in solid:
            cells = part[part["metric"] == metric]
            worst = cells.loc[cells["ci_low"].idxmin()]
            if worst["ci_low"] > SOLID:
                parts.append(
                    f"{LABELS[metric]} holds up (AUROC {cells['auroc'].min():.3f}–{cells['auroc'].max():.3f})"
                )
            else:
                parts.append(
                    f"{LABELS[metric]} does not (AUROC {worst['auroc']:.3f}, CI [{worst['ci_low']:.3f}, "
                    f"{worst['ci_high']:.3f}] at {key}={worst['level']})"
                )
        head = f"**{regime}** ({span}): solid at {where}: "
        sentences.append(head + "; ".join(parts) + ".")
    return sentences


def instrument_names() -> dict[str, str]:
    """Job variant -> the `conf/instrument` or `conf/reading` option that makes it ("" -> "default"):
    the claims map's column names. The variant is built as `study.pipeline.variant` builds a job's."""
    names = {variant_name({"reading": p.stem}): p.stem for p in sorted((CONF / "reading").glob("*.yaml"))}
    names.pop("reading=ours", None)  # ours is the default reading: its jobs are the default column
    for path in sorted((CONF / "instrument").glob("*.yaml")):
        choices = {}
        for item in OmegaConf.load(path).get("defaults", []):
            for key, value in item.items():  # `override /sim: default`
                choices[str(key).removeprefix("override /")] = str(value)
        names[variant_name({g: choices[g] for g in NAMED if g in choices})] = path.stem
    return names


def is_paper_grid(results: pd.DataFrame) -> bool:
    """True if the table holds every (paper regime, condition) of the paper's grid at least once."""
    have = set(zip(results["regime"], results["metric"], strict=True))
    return {(r, m) for r in REGIMES for m in PAPER_CONDITIONS} <= have


def claims_map(
    results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED, sources: pd.DataFrame | None = None
) -> pd.DataFrame:
    """Claims C1..C10 (rows) x testbed/learner variants (columns) -> 'yes' / 'no' / 'inconclusive'.

    `results` holds every variant (load it with `variant=None`); only full jobs count, and each
    variant is judged on its own paper-grid jobs and seeds with the same bootstrap as the claims page
    (a dose sweep's anchor and single-injector regimes share the default variant but not its grid).
    `sources` (`readings.job_sources`) lets a reading count the jobs it shares with an earlier one.
    """
    data = paper_grid(with_shared_jobs(results, sources))
    data = data[data["success"].notna()] if "success" in data else data
    columns, names = {}, instrument_names()
    for variant, part in data.groupby(data["variant"].fillna(""), sort=True):
        if not is_paper_grid(part):
            continue  # a dose or severity variant: not the paper's grid, so no claims to judge
        checked = check_claims(part, n_boot, seed).set_index("claim")
        columns[names.get(variant, variant or DEFAULT_VARIANT)] = checked["holds"] + checked["n_seeds"].map(
            " ({} seeds)".format
        )
    return pd.DataFrame(columns)


def claims_map_sentence(table: pd.DataFrame) -> str:
    """Which claims keep their verdict across the instruments of the map and which change it."""
    if table.empty:
        return "No instrument variant has a complete paper grid in this sweep: run `make claims-map`."
    verdicts = table.apply(lambda col: col.str.split(" ").str[0])
    stable = verdicts.nunique(axis=1) == 1
    same = ", ".join(f"{c} ({verdicts.loc[c].iloc[0]})" for c in verdicts.index[stable]) or "none"
    moved = ", ".join(
        f"{c} ({', '.join(f'{v}: {verdicts.loc[c, v]}' for v in verdicts.columns)})"
        for c in verdicts.index[~stable]
    )
    text = (
        f"Over {len(table.columns)} instrument(s) ({', '.join(table.columns)}): the same verdict for {same}."
    )
    return text + (f" A different verdict for {moved}." if moved else "")
