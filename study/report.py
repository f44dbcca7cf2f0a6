"""Shared logic of the executable paper: load saved results, tabulate, bootstrap, check claims.

The notebooks under `notebooks/` stay thin and call into this module, so every
number they print is computed here from a sweep's saved outputs (or read from
`study.reference`) and the logic is unit-tested. Nothing here simulates or trains.

Conventions (stated once, used everywhere):
- "sd" is the population standard deviation over seeds (ddof=0), which is what the
  paper's tables use (e.g. its 55.3 +- 0.9 is consistent with three seeds only at ddof=0).
- Success is reported in percent (`success` = 100 * `success_rate`).
- A 95% CI is a percentile bootstrap over seeds: seeds are resampled with replacement
  (a fixed RNG seed makes it deterministic) and every statistic is recomputed from the
  resampled seeds' means, so metrics that share a seed stay paired.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from study import reference as ref

REGIMES: tuple[str, ...] = ("subtle", "structural")
METRICS: tuple[str, ...] = (
    "smoothness",
    "entropy",
    "length",
    "iforest",
    "ensemble",
    "knn",
    "alignment",
    "oracle",
    "none",
)
DETECTORS: tuple[str, ...] = METRICS[:7]  # the seven audited curation metrics
ACTION_ONLY: tuple[str, ...] = ("smoothness", "entropy", "length", "iforest", "ensemble")
STATE_AWARE: tuple[str, ...] = ("knn", "alignment")
DEFECTS: dict[str, tuple[str, ...]] = {
    "subtle": ("action_noise", "tremor", "truncation", "detour"),
    "structural": ("early_release",),
}
LABELS: dict[str, str] = {
    "smoothness": "smoothness",
    "entropy": "entropy",
    "length": "length",
    "iforest": "isolation forest",
    "ensemble": "ensemble",
    "knn": "kNN",
    "alignment": "trajectory alignment",
    "oracle": "oracle (clean only)",
    "none": "no curation",
}
OUTPUTS_ENV = "DEMO_AUDIT_OUTPUTS"
KEYS = ["regime", "metric", "seed"]
_EMPTY = pd.Series([], dtype=float)

# Thresholds of the claim checks (see `claims()`); changing one changes a verdict, never a sentence.
CHANCE_BAND = 0.10  # "near chance": |AUROC - 0.5| < 0.10
CLEAR_DETECTOR = 0.60  # "clear detector": AUROC > 0.60 (CI lower bound above it)
INVERTED = 0.5 - CHANCE_BAND  # "inverted": AUROC < 0.40, clearly below chance
MIN_EFFECT = 5.0  # "improves"/"clear gap": a success difference above 5 percentage points
AT_TOLERANCE = 2.0  # "at or below no curation": no more than 2 points above it
MOST_OF_GAP = 0.5  # "closes most of the gap": gap recovered > 0.5
COMPARABLE_AUROC = 0.15  # "comparable AUROC": |difference| < 0.15
DIFFERENT_SHARE = 0.25  # "very different share of the gap": |difference in recovered| > 0.25
EXACT_TOL = 0.01  # "AUROC is x": within 0.01 of x
MIN_SEEDS = 2  # with fewer seeds there is no spread to bootstrap: every verdict is inconclusive
N_BOOT = 2000
BOOT_SEED = 0


# ---------------------------------------------------------------- loading and bookkeeping


def resolve_outputs(default: str | Path) -> Path:
    """The outputs folder to report on: $DEMO_AUDIT_OUTPUTS wins over the notebook's parameter."""
    return Path(os.environ.get(OUTPUTS_ENV) or default).expanduser().resolve()


def load_results(outputs: Path) -> pd.DataFrame:
    """Finished jobs of a sweep (one row each), from results.parquet, results.csv, or the job folders.

    Always returns a frame with at least the key columns, `auroc` and `success`, so an empty or
    partial sweep never raises downstream.
    """
    outputs = Path(outputs)
    table: pd.DataFrame | None = None
    for name, reader in (("results.parquet", pd.read_parquet), ("results.csv", pd.read_csv)):
        if (outputs / name).exists():
            table = reader(outputs / name)
            break
    if table is None and (outputs / "runs").is_dir():
        from study.aggregate import collect  # reads saved result.json files only

        table, _ = collect(outputs)
    if table is None:
        table = pd.DataFrame()
    for column in ["regime", "metric", "scale", "status"]:
        if column not in table:
            table[column] = pd.Series(dtype=object)
    for column in ["seed", "auroc", "success_rate"]:
        if column not in table:
            table[column] = pd.Series(dtype=float)
    table = table[table["status"].isna() | (table["status"] == "ok")].copy()
    table["seed"] = pd.to_numeric(table["seed"], errors="coerce").astype("Int64")
    table["auroc"] = pd.to_numeric(table["auroc"], errors="coerce")
    table["success"] = 100.0 * pd.to_numeric(table["success_rate"], errors="coerce")
    return table.reset_index(drop=True)


def seeds_of(results: pd.DataFrame) -> list[int]:
    """Seeds that appear anywhere in the table, sorted."""
    return sorted(int(s) for s in results["seed"].dropna().unique())


def expected_grid(results: pd.DataFrame) -> pd.DataFrame:
    """All (regime, metric, seed) a complete sweep would hold: both regimes x 9 metrics x seeds present."""
    rows = [(r, m, s) for r in REGIMES for m in METRICS for s in seeds_of(results)]
    return pd.DataFrame(rows, columns=KEYS)


def missing_jobs(results: pd.DataFrame, outputs: Path | None = None) -> pd.DataFrame:
    """Jobs of the expected grid without a finished row; status 'failed' if a failure.json exists."""
    have = set(zip(results["regime"], results["metric"], results["seed"].astype(float), strict=True))
    rows = []
    for r, m, s in expected_grid(results).itertuples(index=False):
        if (r, m, float(s)) in have:
            continue
        status = "missing"
        if outputs is not None and (Path(outputs) / "runs" / r / m / f"seed={s}" / "failure.json").exists():
            status = "failed"
        rows.append((r, m, s, status))
    return pd.DataFrame(rows, columns=[*KEYS, "status"])


def missing_note(results: pd.DataFrame, outputs: Path | None = None) -> str:
    """One markdown paragraph saying what the sweep holds and which jobs are missing."""
    if results.empty:
        return f"**No finished jobs** found in `{outputs}`: every table below is empty."
    seeds = seeds_of(results)
    scales = ", ".join(sorted(str(s) for s in results["scale"].dropna().unique())) or "unknown"
    head = f"{len(results)} finished jobs, scale `{scales}`, seeds {seeds}."
    missing = missing_jobs(results, outputs)
    if missing.empty:
        return head + " The grid (2 regimes x 9 metrics x these seeds) is complete."
    listed = ", ".join(f"{r}/{m}/seed={s} ({st})" for r, m, s, st in missing.itertuples(index=False))
    return head + f" **{len(missing)} job(s) missing** — the report covers what is there: {listed}."


# ---------------------------------------------------------------- tables


def fmt_mean_sd(mean: float | None, sd: float | None, digits: int = 3) -> str:
    """'0.968 ± 0.004'; a dash for a missing value (a missing job or a row the paper lacks)."""
    if mean is None or not np.isfinite(mean):
        return "—"
    if sd is None or not np.isfinite(sd):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {sd:.{digits}f}"


def with_success(results: pd.DataFrame) -> pd.DataFrame:
    """The table with `success` in percent, for tables that did not come through `load_results`."""
    if "success" in results or "success_rate" not in results:
        return results
    return results.assign(success=100.0 * pd.to_numeric(results["success_rate"], errors="coerce"))


def summary(results: pd.DataFrame, quantity: str) -> pd.DataFrame:
    """Mean, population sd and seed count of one column per (regime, metric); NaN rows dropped."""
    columns = ["regime", "metric", "mean", "sd", "n"]
    results = with_success(results)
    if quantity not in results or results.empty:
        return pd.DataFrame(columns=columns)
    data = results.dropna(subset=[quantity])
    if data.empty:
        return pd.DataFrame(columns=columns)
    grouped = data.groupby(["regime", "metric"])[quantity]
    out = pd.DataFrame(
        {
            "mean": grouped.mean(),
            "sd": grouped.std(ddof=0),
            "n": grouped.size(),
        }
    ).reset_index()
    return out[columns]


def _lookup(stats: pd.DataFrame, regime: str, metric: str) -> tuple[float, float, int]:
    row = stats[(stats["regime"] == regime) & (stats["metric"] == metric)]
    if row.empty:
        return np.nan, np.nan, 0
    return float(row["mean"].iloc[0]), float(row["sd"].iloc[0]), int(row["n"].iloc[0])


def comparison_table(results: pd.DataFrame, quantity: str, regime: str, digits: int = 3) -> pd.DataFrame:
    """Ours (mean ± sd over seeds) beside the paper's value, one row per metric, in the paper's row order.

    `quantity` is "auroc" or "success". Metrics the paper omits show a dash in `paper`;
    metrics we lack show a dash in `ours` and 0 seeds.
    """
    metrics = list(DETECTORS) if quantity == "auroc" else list(METRICS)
    paper_order = [m for m in ref.TABLES[quantity].get(regime, {}) if m in metrics]
    order = paper_order + [m for m in metrics if m not in paper_order]
    stats = summary(results, quantity)
    rows = []
    for metric in order:
        mean, sd, n = _lookup(stats, regime, metric)
        paper = ref.reference(quantity, regime, metric)
        p_mean = paper.mean if paper else np.nan
        rows.append(
            {
                "metric": LABELS[metric],
                "key": metric,
                "ours": fmt_mean_sd(mean, sd, digits),
                "paper": fmt_mean_sd(p_mean, paper.sd if paper else None, digits),
                "ours − paper": f"{mean - p_mean:+.{digits}f}" if np.isfinite(mean - p_mean) else "—",
                "seeds": n,
                "ours_mean": mean,
                "ours_sd": sd,
                "paper_mean": p_mean,
            }
        )
    return pd.DataFrame(rows)


def shown(table: pd.DataFrame) -> pd.DataFrame:
    """The human columns of a `comparison_table` (drops the numeric helpers)."""
    return table[["metric", "ours", "paper", "ours − paper", "seeds"]].set_index("metric")


def per_defect_table(results: pd.DataFrame, regime: str = "subtle", digits: int = 3) -> pd.DataFrame:
    """AUROC of clean vs each injector alone, mean ± sd over seeds, one row per detector."""
    data = results[results["regime"] == regime]
    rows = []
    for metric in DETECTORS:
        row: dict[str, object] = {"metric": LABELS[metric]}
        sub = data[data["metric"] == metric]
        for defect in DEFECTS.get(regime, ()):
            col = f"auroc_{defect}"
            values = pd.to_numeric(sub[col], errors="coerce").dropna() if col in sub else _EMPTY
            row[defect] = fmt_mean_sd(values.mean() if len(values) else np.nan, values.std(ddof=0), digits)
        rows.append(row)
    return pd.DataFrame(rows).set_index("metric")


# ---------------------------------------------------------------- bootstrap over seeds


def bootstrap_ci(
    values: Sequence[float], n_boot: int = N_BOOT, seed: int = BOOT_SEED, level: float = 0.95
) -> tuple[float, float]:
    """Percentile CI of the mean of per-seed values, resampling seeds with replacement (deterministic)."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return np.nan, np.nan
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), size=(n_boot, len(x)))].mean(axis=1)
    alpha = (1 - level) / 2
    return float(np.quantile(means, alpha)), float(np.quantile(means, 1 - alpha))


class Means:
    """Per-(quantity, regime, metric) seed means for B resamples at once: `m(q, r, metric)` -> (B,)."""

    def __init__(self, values: np.ndarray, columns: dict[tuple[str, str, str], int]) -> None:
        self.values, self.columns = values, columns

    @property
    def size(self) -> int:
        return self.values.shape[0]

    def __call__(self, quantity: str, regime: str, metric: str) -> np.ndarray:
        j = self.columns.get((quantity, regime, metric))
        return np.full(self.size, np.nan) if j is None else self.values[:, j]

    @classmethod
    def paper(cls) -> Means:
        """The paper's table means as a single 'resample', so claims evaluate on it the same way."""
        cols, vals = {}, []
        for quantity, table in ref.TABLES.items():
            for regime, rows in table.items():
                for metric, value in rows.items():
                    if value is not None:
                        cols[(quantity, regime, metric)] = len(vals)
                        vals.append(value.mean)
        return cls(np.array([vals], dtype=float), cols)


def seed_matrix(results: pd.DataFrame) -> tuple[np.ndarray, dict[tuple[str, str, str], int]]:
    """(n_seeds, n_columns) matrix of auroc and success per (regime, metric); NaN where a job is missing."""
    results = with_success(results)
    seeds = seeds_of(results)
    cols: dict[tuple[str, str, str], int] = {}
    blocks: list[np.ndarray] = []
    if results.empty:
        return np.empty((0, 0)), cols
    for quantity in ("auroc", "success"):
        wide = results.pivot_table(
            index="seed", columns=["regime", "metric"], values=quantity, aggfunc="mean"
        )
        wide = wide.reindex(seeds)
        for key in wide.columns:
            cols[(quantity, *key)] = len(cols)
            blocks.append(wide[key].to_numpy(dtype=float))
    matrix = np.column_stack(blocks) if blocks else np.empty((len(seeds), 0))
    return matrix, cols


def resampled_means(
    results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED
) -> tuple[Means, Means]:
    """(point estimate over all seeds, n_boot bootstrap resamples of the seeds)."""
    matrix, cols = seed_matrix(results)
    n = matrix.shape[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: a metric missing in a resample
        point = np.nanmean(matrix, axis=0, keepdims=True) if n else np.full((1, len(cols)), np.nan)
        if n:
            idx = np.random.default_rng(seed).integers(0, n, size=(n_boot, n))
            boot = np.nanmean(matrix[idx], axis=1)
        else:
            boot = np.full((n_boot, len(cols)), np.nan)
    return Means(point, cols), Means(boot, cols)


def _ci(samples: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    finite = samples[np.isfinite(samples)]
    if len(finite) == 0:
        return np.nan, np.nan
    alpha = (1 - level) / 2
    return float(np.quantile(finite, alpha)), float(np.quantile(finite, 1 - alpha))


def gap_recovered(m: Means, regime: str, metric: str) -> np.ndarray:
    """(metric − none) / (oracle − none) in success; NaN where there is no positive gap to recover."""
    none, oracle = m("success", regime, "none"), m("success", regime, "oracle")
    gap = oracle - none
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(gap > 0, (m("success", regime, metric) - none) / gap, np.nan)


def gap_table(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Share of the oracle-vs-none success gap each metric recovers, per regime, with a seed-bootstrap CI."""
    point, boot = resampled_means(results, n_boot, seed)
    paper = Means.paper()
    rows = []
    for regime in REGIMES:
        gap = float((point("success", regime, "oracle") - point("success", regime, "none"))[0])
        for metric in DETECTORS:
            lo, hi = _ci(gap_recovered(boot, regime, metric))
            rows.append(
                {
                    "regime": regime,
                    "metric": metric,
                    "label": LABELS[metric],
                    "recovered": float(gap_recovered(point, regime, metric)[0]),
                    "ci_low": lo,
                    "ci_high": hi,
                    "paper": float(gap_recovered(paper, regime, metric)[0]),
                    "gap_points": gap,
                }
            )
    return pd.DataFrame(rows)


def lift_table(
    results: pd.DataFrame, regime: str, n_boot: int = N_BOOT, seed: int = BOOT_SEED
) -> pd.DataFrame:
    """Success of each metric minus no curation (points), seed-paired bootstrap CI, beside the paper's."""
    point, boot = resampled_means(results, n_boot, seed)
    paper = Means.paper()
    rows = []
    for metric in DETECTORS:
        lift = _lift(regime, metric)
        lo, hi = _ci(lift(boot))
        rows.append(
            {
                "metric": LABELS[metric],
                "ours − none": float(lift(point)[0]),
                "ci_low": lo,
                "ci_high": hi,
                "paper − none": float(lift(paper)[0]),
            }
        )
    return pd.DataFrame(rows).set_index("metric")


# ---------------------------------------------------------------- claims C1..C10


@dataclass(frozen=True)
class Part:
    """One condition of a claim: `value(means)` compared to `threshold` by `op` ('>', '<' or '≈')."""

    label: str
    value: Callable[[Means], np.ndarray]
    op: str
    threshold: float
    tol: float = 0.0

    def margin(self, m: Means) -> np.ndarray:
        """Positive exactly when the condition holds, so a CI above 0 means 'holds'."""
        v = self.value(m)
        if self.op == ">":
            return v - self.threshold
        if self.op == "<":
            return self.threshold - v
        return self.tol - np.abs(v - self.threshold)

    @property
    def rule(self) -> str:
        if self.op == "≈":
            return f"within ±{self.tol:g} of {self.threshold:g}"
        return f"{self.op} {self.threshold:g}"


@dataclass(frozen=True)
class Claim:
    cid: str
    statement: str
    parts: tuple[Part, ...]


def _best(m: Means, quantity: str, regime: str, metrics: Sequence[str]) -> np.ndarray:
    """Element-wise max over metrics; NaN if any is missing, so a claim never passes on a partial set."""
    return np.max(np.vstack([m(quantity, regime, k) for k in metrics]), axis=0)


def _auroc(regime: str, metric: str) -> Callable[[Means], np.ndarray]:
    return lambda m: m("auroc", regime, metric)


def _lift(regime: str, metric: str) -> Callable[[Means], np.ndarray]:
    """Success of a metric minus success with no curation, in points."""
    return lambda m: m("success", regime, metric) - m("success", regime, "none")


def _gap(regime: str) -> Callable[[Means], np.ndarray]:
    return lambda m: m("success", regime, "oracle") - m("success", regime, "none")


def inverted_on_structural() -> tuple[str, ...]:
    """Action-only metrics the paper's Table II puts below chance (the 'inverted' ones of claim C8)."""
    return tuple(
        k for k in ACTION_ONLY if (r := ref.reference("auroc", "structural", k)) is not None and r.mean < 0.5
    )


def claims() -> tuple[Claim, ...]:
    """The paper's ten claims as conditions on seed means; every threshold is a module constant."""
    s, st = "subtle", "structural"
    others = [k for k in DETECTORS if k != "iforest"]
    rest = [k for k in DETECTORS if k not in ("iforest", "knn")]
    inverted = inverted_on_structural()
    length_s, length_st = ref.reference("auroc", s, "length"), ref.reference("auroc", st, "length")
    return (
        Claim(
            "C1",
            "subtle: isolation forest has the best AUROC, kNN the second best",
            (
                Part(
                    "iforest − best other detector (AUROC, subtle)",
                    lambda m: m("auroc", s, "iforest") - _best(m, "auroc", s, others),
                    ">",
                    0.0,
                ),
                Part(
                    "kNN − best detector other than iforest, kNN (AUROC, subtle)",
                    lambda m: m("auroc", s, "knn") - _best(m, "auroc", s, rest),
                    ">",
                    0.0,
                ),
            ),
        ),
        Claim(
            "C2",
            "structural: isolation forest near chance; kNN and alignment the only clear detectors",
            (
                Part("iforest AUROC (structural)", _auroc(st, "iforest"), "≈", 0.5, CHANCE_BAND),
                Part("kNN AUROC (structural)", _auroc(st, "knn"), ">", CLEAR_DETECTOR),
                Part("alignment AUROC (structural)", _auroc(st, "alignment"), ">", CLEAR_DETECTOR),
                Part(
                    "best action-only AUROC (structural)",
                    lambda m: _best(m, "auroc", st, ACTION_ONLY),
                    "<",
                    CLEAR_DETECTOR,
                ),
            ),
        ),
        Claim(
            "C3",
            "structural: smoothness and entropy score below chance",
            (
                Part("smoothness AUROC (structural)", _auroc(st, "smoothness"), "<", 0.5),
                Part("entropy AUROC (structural)", _auroc(st, "entropy"), "<", 0.5),
            ),
        ),
        Claim(
            "C4",
            "subtle: entropy is inverted and the ensemble inherits the inversion",
            (
                Part("entropy AUROC (subtle)", _auroc(s, "entropy"), "<", INVERTED),
                Part("ensemble AUROC (subtle)", _auroc(s, "ensemble"), "<", INVERTED),
            ),
        ),
        Claim(
            "C5",
            "subtle: a clear oracle-vs-contaminated gap that isolation forest mostly closes",
            (
                Part("oracle − none success gap, points (subtle)", _gap(s), ">", MIN_EFFECT),
                Part(
                    "iforest share of the gap recovered (subtle)",
                    lambda m: gap_recovered(m, s, "iforest"),
                    ">",
                    MOST_OF_GAP,
                ),
            ),
        ),
        Claim(
            "C6",
            "structural: the oracle-vs-contaminated gap is larger than on subtle",
            (Part("gap structural − gap subtle, points", lambda m: _gap(st)(m) - _gap(s)(m), ">", 0.0),),
        ),
        Claim(
            "C7",
            "structural: kNN recovers part of the gap; no action-only metric improves on no curation",
            (
                Part("kNN − none success, points (structural)", _lift(st, "knn"), ">", MIN_EFFECT),
                Part(
                    "oracle − kNN success, points (structural)",
                    lambda m: m("success", st, "oracle") - m("success", st, "knn"),
                    ">",
                    0.0,
                ),
                Part(
                    "best action-only − none success, points (structural)",
                    lambda m: _best(m, "success", st, ACTION_ONLY) - m("success", st, "none"),
                    "<",
                    MIN_EFFECT,
                ),
            ),
        ),
        Claim(
            "C8",
            f"structural: the inverted action-only metrics ({', '.join(inverted)}) sit at or "
            "below no curation",
            (
                Part(
                    "best inverted − none success, points (structural)",
                    lambda m: _best(m, "success", st, inverted) - m("success", st, "none"),
                    "<",
                    AT_TOLERANCE,
                ),
            ),
        ),
        Claim(
            "C9",
            "structural: kNN and alignment detect comparably but recover very different gap shares",
            (
                Part(
                    "|kNN − alignment| AUROC (structural)",
                    lambda m: np.abs(m("auroc", st, "knn") - m("auroc", st, "alignment")),
                    "<",
                    COMPARABLE_AUROC,
                ),
                Part(
                    "|kNN − alignment| share of the gap recovered (structural)",
                    lambda m: np.abs(gap_recovered(m, st, "knn") - gap_recovered(m, st, "alignment")),
                    ">",
                    DIFFERENT_SHARE,
                ),
            ),
        ),
        Claim(
            "C10",
            "length AUROC is the paper's value on subtle and on structural",
            (
                Part(
                    "length AUROC (subtle)",
                    _auroc(s, "length"),
                    "≈",
                    length_s.mean if length_s else np.nan,
                    EXACT_TOL,
                ),
                Part(
                    "length AUROC (structural)",
                    _auroc(st, "length"),
                    "≈",
                    length_st.mean if length_st else np.nan,
                    EXACT_TOL,
                ),
            ),
        ),
    )


def verdict(point: float, lo: float, hi: float, n_seeds: int) -> str:
    """'yes' if the margin's CI is above 0, 'no' if at or below 0, else (or too few seeds) 'inconclusive'."""
    if n_seeds < MIN_SEEDS or not (np.isfinite(point) and np.isfinite(lo) and np.isfinite(hi)):
        return "inconclusive"
    if lo > 0:
        return "yes"
    if hi <= 0:
        return "no"
    return "inconclusive"


def _fmt(x: float) -> str:
    return f"{x:.3g}" if np.isfinite(x) else "n/a"


def check_claim_parts(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Every condition of every claim: the paper's value, ours, its 95% CI, and its own verdict."""
    point, boot = resampled_means(results, n_boot, seed)
    paper, n_seeds = Means.paper(), len(seeds_of(results))
    rows = []
    for claim in claims():
        for part in claim.parts:
            value, margin = float(part.value(point)[0]), float(part.margin(point)[0])
            lo, hi = _ci(part.value(boot))
            m_lo, m_hi = _ci(part.margin(boot))
            rows.append(
                {
                    "claim": claim.cid,
                    "condition": part.label,
                    "rule": part.rule,
                    "paper": float(part.value(paper)[0]),
                    "ours": value,
                    "ci_low": lo,
                    "ci_high": hi,
                    "holds": verdict(margin, m_lo, m_hi, n_seeds),
                    "paper_holds": bool(part.margin(paper)[0] > 0),
                }
            )
    return pd.DataFrame(rows)


def check_claims(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """One row per claim C1..C10; the number is the claim's smallest condition margin (> 0: holds).

    A claim is a conjunction, so its margin is the minimum of its conditions' margins,
    recomputed in each bootstrap resample; `holds` is 'yes' if that CI is above 0, and
    'no' as soon as one condition clearly fails, even if another cannot be evaluated.
    """
    point, boot = resampled_means(results, n_boot, seed)
    paper, n_seeds = Means.paper(), len(seeds_of(results))
    rows = []
    for claim in claims():
        ours_parts = np.vstack([p.margin(point) for p in claim.parts])
        boot_parts = np.vstack([p.margin(boot) for p in claim.parts])
        ours = float(np.min(ours_parts))  # NaN if any condition cannot be evaluated
        lo, hi = _ci(np.min(boot_parts, axis=0))  # resamples lacking a condition drop out
        part_verdicts = [
            verdict(float(m[0]), *_ci(b), n_seeds) for m, b in zip(ours_parts, boot_parts, strict=True)
        ]
        holds = "no" if "no" in part_verdicts else verdict(ours, lo, hi, n_seeds)
        detail = "; ".join(
            f"{p.label}: {_fmt(float(p.value(point)[0]))} (paper {_fmt(float(p.value(paper)[0]))}), "
            f"needs {p.rule}"
            for p in claim.parts
        )
        rows.append(
            {
                "claim": claim.cid,
                "statement": claim.statement,
                "paper": float(np.min(np.vstack([p.margin(paper) for p in claim.parts]))),
                "ours": ours,
                "ci_low": lo,
                "ci_high": hi,
                "holds": holds,
                "n_seeds": n_seeds,
                "detail": detail,
            }
        )
    return pd.DataFrame(rows)


def claim_sentence(row: pd.Series) -> str:
    """A sentence built from a computed verdict, so the prose can never contradict the table."""
    tail = {
        "yes": "reproduces: the 95% CI of its margin lies above 0",
        "no": "does not reproduce: the 95% CI of its margin lies at or below 0",
        "inconclusive": "is inconclusive: the CI straddles 0, or there are too few seeds to tell",
    }[row["holds"]]
    return (
        f"**{row['claim']}** ({row['statement']}) {tail} (margin {_fmt(row['ours'])}, "
        f"CI [{_fmt(row['ci_low'])}, {_fmt(row['ci_high'])}], paper {_fmt(row['paper'])})."
    )


def verdict_note(results: pd.DataFrame, ids: Sequence[str]) -> str:
    """Markdown: the computed verdict of the named claims, one sentence each."""
    checked = check_claims(results)
    rows = checked[checked["claim"].isin(ids)]
    return "\n".join(f"- {claim_sentence(row)}" for _, row in rows.iterrows())


# ---------------------------------------------------------------- saved per-job data and figures


def load_scores(outputs: Path, regime: str, metric: str, seed: int) -> pd.DataFrame | None:
    """A job's per-demo scores.csv, or None if the job has none."""
    path = Path(outputs) / "runs" / regime / metric / f"seed={seed}" / "scores.csv"
    return pd.read_csv(path) if path.exists() else None


def roc_table(outputs: Path, results: pd.DataFrame, regime: str) -> pd.DataFrame:
    """Long table (metric, seed, fpr, tpr) of ROC curves, clean = positive, for the jobs that exist."""
    from study.detection import roc_curve

    frames = []
    for metric in DETECTORS:
        for seed in seeds_of(results[(results["regime"] == regime) & (results["metric"] == metric)]):
            scores = load_scores(outputs, regime, metric, seed)
            if scores is None:
                continue
            is_clean = (scores["defect"] == "clean").to_numpy()
            if is_clean.all() or not is_clean.any():
                continue
            fpr, tpr = roc_curve(scores["score"].to_numpy(), is_clean)
            frames.append(pd.DataFrame({"metric": LABELS[metric], "seed": seed, "fpr": fpr, "tpr": tpr}))
    if not frames:
        return pd.DataFrame(columns=["metric", "seed", "fpr", "tpr"])
    return pd.concat(frames, ignore_index=True)


def find_pool(outputs: Path, regime: str, seed: int | None = None) -> Path | None:
    """The newest cached demo pool of a regime (of `seed` if given), or None."""
    pattern = f"{regime}-seed{seed}-*.npz" if seed is not None else f"{regime}-seed*-*.npz"
    paths = sorted((Path(outputs) / "cache" / "datasets").glob(pattern), key=lambda p: p.stat().st_mtime)
    return paths[-1] if paths else None


def figures_dir(outputs: Path) -> Path:
    path = Path(outputs) / "figures"
    path.mkdir(parents=True, exist_ok=True)
    return path


def save_figure(fig, outputs: Path, name: str) -> list[Path]:  # noqa: ANN001 - a matplotlib Figure
    """Save a figure as PNG and PDF under <outputs>/figures/ (the paper's figures are both)."""
    paths = [figures_dir(outputs) / f"{name}.{ext}" for ext in ("png", "pdf")]
    for path in paths:
        fig.savefig(path, bbox_inches="tight", dpi=150)
    return paths


def note_figure(ax, text: str) -> None:  # noqa: ANN001 - a matplotlib Axes
    """Mark an empty panel so a missing job shows up as a note, not as a blank or a crash."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=10, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


def run_info(outputs: Path, results: pd.DataFrame) -> dict[str, object]:
    """Scale, seeds and sizes of the sweep, read from its result table and one result.json."""
    info: dict[str, object] = {
        "scale": sorted(results["scale"].dropna().unique().tolist()),
        "seeds": seeds_of(results),
        "jobs": len(results),
    }
    for column in ("pool_size", "n_train_demos", "n_rollouts", "keep_fraction"):
        if column in results and results[column].notna().any():
            info[column] = sorted(results[column].dropna().unique().tolist())
    if "path" in results and len(results):
        result = Path(outputs) / str(results["path"].iloc[0]) / "result.json"
        if result.exists():
            info["example_job"] = json.loads(result.read_text()).get("config_hash")
    return info
