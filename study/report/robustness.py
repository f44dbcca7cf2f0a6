"""The robustness study's tables: dose-response, severity sweeps and the claims map across variants.

Each is computed from a sweep's saved results with the same seed bootstrap as the
paper's tables (`study.report.bootstrap`); nothing here simulates or trains.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pandas as pd

from study.data.defects import INJECTORS, PAPER_REGIMES, DefectParams
from study.metrics import DETECTORS, LABELS, NO_CURATION, PAPER_CONDITIONS
from study.report.bootstrap import BOOT_SEED, N_BOOT, ci
from study.report.verdicts import check_claims

DOSE_REGIMES: tuple[str, ...] = (*INJECTORS, *PAPER_REGIMES)  # each injector alone, then the paper's mixes
DEFAULT_CONTAMINATION = 0.4  # what a regime file sets; the dose sweep varies it
DEFAULT_VARIANT = "default"  # how the claims map names the default testbed and learner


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
    """Each row's contamination: its variant's `regime.contamination`, else the regime files' 0.4."""
    if "regime.contamination" not in results:
        return pd.Series(DEFAULT_CONTAMINATION, index=results.index, dtype=float)
    return pd.to_numeric(results["regime.contamination"], errors="coerce").fillna(DEFAULT_CONTAMINATION)


def dose_table(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Success (mean, 95% CI over seeds) per (regime, condition, contamination), and the paired change
    against the same condition's uncontaminated pool (contamination 0) of the same seed."""
    column = success_column(results)
    data = results.assign(contamination=contamination_of(results))
    rows = []
    for (regime, metric), part in data.groupby(["regime", "metric"]):
        wide = part.pivot_table(index="seed", columns="contamination", values=column, aggfunc="mean")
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
    columns = ["regime", "metric", "contamination", "success", "ci_low", "ci_high", "n_seeds"]
    table = pd.DataFrame(rows, columns=[*columns, "change", "change_low", "change_high"])
    return table.sort_values(["regime", "metric", "contamination"]).reset_index(drop=True)


def onset_of_harm(dose: pd.DataFrame, metric: str = NO_CURATION) -> pd.DataFrame:
    """Per regime, the lowest contamination at which success is clearly below the clean pool's:
    the 95% CI of the paired change (same seeds, contamination c minus 0) lies wholly below 0."""
    rows = []
    for regime in [r for r in DOSE_REGIMES if r in set(dose["regime"])]:
        part = dose[(dose["regime"] == regime) & (dose["metric"] == metric) & (dose["contamination"] > 0)]
        hurt = part[part["change_high"] < 0]
        tested = sorted(part["contamination"])
        onset = float(hurt["contamination"].min()) if len(hurt) else np.nan
        if not tested:
            text = "not measured (no contaminated pools)"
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


def is_paper_grid(results: pd.DataFrame) -> bool:
    """True if the table holds every (paper regime, condition) of the paper's grid at least once."""
    have = set(zip(results["regime"], results["metric"], strict=True))
    return {(r, m) for r in PAPER_REGIMES for m in PAPER_CONDITIONS} <= have


def claims_map(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Claims C1..C10 (rows) x testbed/learner variants (columns) -> 'yes' / 'no' / 'inconclusive'.

    `results` holds every variant (load it with `variant=None`); only full jobs count, and each
    variant is judged on its own seeds with the same bootstrap as the claims page.
    """
    data = results if "stage" not in results else results[results["stage"].fillna("full") == "full"]
    data = data[data["success"].notna()] if "success" in data else data
    columns = {}
    for variant, part in data.groupby(data["variant"].fillna(""), sort=True):
        if not is_paper_grid(part):
            continue  # a dose or severity variant: not the paper's grid, so no claims to judge
        checked = check_claims(part, n_boot, seed).set_index("claim")
        columns[variant or DEFAULT_VARIANT] = checked["holds"] + checked["n_seeds"].map(" ({} seeds)".format)
    return pd.DataFrame(columns)
