"""Tables of the executable paper: ours (mean ± sd over seeds) beside the paper's numbers.

"sd" is the population standard deviation over seeds (ddof=0), which is what the
paper's tables use (its 55.3 ± 0.9 fits three seeds only at ddof=0). Success is in
percent (`success` = 100 * `success_rate`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from study.data.defects import PAPER_REGIMES
from study.metrics import LABELS, family_of
from study.report import reference as ref
from study.report.bootstrap import BOOT_SEED, N_BOOT, Means, ci, gap_recovered, resampled_means
from study.report.claims import lift
from study.report.results import REGIMES, reported_conditions, reported_detectors, with_success


def fmt_mean_sd(mean: float | None, sd: float | None, digits: int = 3) -> str:
    """'0.968 ± 0.004'; a dash for a missing value (a missing job or a row the paper lacks)."""
    if mean is None or not np.isfinite(mean):
        return "—"
    if sd is None or not np.isfinite(sd):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {sd:.{digits}f}"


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
    metrics we lack show a dash in `ours` and 0 seeds. Rows are the paper's metrics, then any
    other registered metric the sweep ran (`reported_detectors`), each with its family.
    """
    metrics = list(reported_detectors(results) if quantity == "auroc" else reported_conditions(results))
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
                "family": family_of(metric),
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
    return table[["metric", "family", "ours", "paper", "ours − paper", "seeds"]].set_index("metric")


def per_defect_table(results: pd.DataFrame, regime: str = "subtle", digits: int = 3) -> pd.DataFrame:
    """AUROC of clean vs each injector alone, mean ± sd over seeds, one row per detector."""
    data = results[results["regime"] == regime]
    rows = []
    for metric in reported_detectors(results):
        row: dict[str, object] = {"metric": LABELS[metric], "family": family_of(metric)}
        sub = data[data["metric"] == metric]
        for defect in PAPER_REGIMES.get(regime, ()):
            col = f"auroc_{defect}"
            values = (
                pd.to_numeric(sub[col], errors="coerce").dropna()
                if col in sub
                else pd.Series([], dtype=float)
            )
            row[defect] = fmt_mean_sd(values.mean() if len(values) else np.nan, values.std(ddof=0), digits)
        rows.append(row)
    return pd.DataFrame(rows).set_index("metric")


def gap_table(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Share of the oracle-vs-none success gap each metric recovers, per regime, with a seed-bootstrap CI."""
    point, boot = resampled_means(results, n_boot, seed)
    paper = Means.paper()
    rows = []
    for regime in REGIMES:
        gap = float((point("success", regime, "oracle") - point("success", regime, "none"))[0])
        for metric in reported_detectors(results):
            lo, hi = ci(gap_recovered(boot, regime, metric))
            rows.append(
                {
                    "regime": regime,
                    "metric": metric,
                    "label": LABELS[metric],
                    "family": family_of(metric),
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
    for metric in reported_detectors(results):
        gain = lift(regime, metric)
        lo, hi = ci(gain(boot))
        rows.append(
            {
                "metric": LABELS[metric],
                "family": family_of(metric),
                "ours − none": float(gain(point)[0]),
                "ci_low": lo,
                "ci_high": hi,
                "paper − none": float(gain(paper)[0]),
            }
        )
    return pd.DataFrame(rows).set_index("metric")
