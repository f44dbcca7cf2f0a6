"""The target the paper says no metric reaches: good in both regimes, under both judges.

A metric meets it when, on seed means,

    detection AUROC               >= TARGET_AUROC     in the subtle and in the structural regime, and
    share of the oracle gap recovered >= TARGET_RECOVERY in both,

the share being (metric - none) / (oracle - none) in success (`gap_recovered`).
Its margin is the smallest of the four (value - threshold), > 0 exactly when it
meets the target; the 95% CI of that margin comes from resampling seeds, and
the verdict reads as for the claims ('yes' above 0, 'no' at or below 0 or as
soon as one condition clearly fails, else 'inconclusive'). Every reported
detector is judged: the paper's seven and any other metric the sweep ran (the
policy-aware ones).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from study.metrics import LABELS, family_of
from study.report.bootstrap import BOOT_SEED, N_BOOT, Means, ci, gap_recovered, resampled_means
from study.report.results import REGIMES, reported_detectors, seeds_of
from study.report.verdicts import verdict

TARGET_AUROC = 0.95
TARGET_RECOVERY = 2 / 3


def _margins(m: Means, metric: str) -> np.ndarray:
    """(4, B) value - threshold of each condition: AUROC per regime, then recovery per regime."""
    auroc = [m("auroc", r, metric) - TARGET_AUROC for r in REGIMES]
    recovery = [gap_recovered(m, r, metric) - TARGET_RECOVERY for r in REGIMES]
    return np.vstack(auroc + recovery)


def target_table(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """One row per reported detector: AUROC and gap recovered per regime, the margin, its CI, the verdict."""
    point, boot = resampled_means(results, n_boot, seed)
    n_seeds = len(seeds_of(results))
    rows = []
    for metric in reported_detectors(results):
        values, resampled = _margins(point, metric)[:, 0], _margins(boot, metric)
        margin = float(np.min(values))  # NaN if a condition cannot be evaluated
        lo, hi = ci(np.min(resampled, axis=0))
        # As for the claims: 'no' as soon as one condition clearly fails, even if another is undefined.
        parts = [verdict(float(v), *ci(b), n_seeds) for v, b in zip(values, resampled, strict=True)]
        row: dict[str, object] = {"metric": LABELS[metric], "key": metric, "family": family_of(metric)}
        for i, regime in enumerate(REGIMES):
            row[f"AUROC {regime}"] = values[i] + TARGET_AUROC
        for i, regime in enumerate(REGIMES):
            row[f"recovered {regime}"] = values[len(REGIMES) + i] + TARGET_RECOVERY
        row |= {
            "margin": margin,
            "ci_low": lo,
            "ci_high": hi,
            "meets": bool(np.isfinite(margin) and margin >= 0),
            "verdict": "no" if "no" in parts else verdict(margin, lo, hi, n_seeds),
        }
        rows.append(row)
    return pd.DataFrame(rows)


def oracle_gaps(results: pd.DataFrame) -> dict[str, float]:
    """Oracle minus no-curation success (points, seed means) per regime; NaN where a job is missing."""
    point, _ = resampled_means(results, n_boot=1)
    return {r: float((point("success", r, "oracle") - point("success", r, "none"))[0]) for r in REGIMES}


def target_note(table: pd.DataFrame, gaps: dict[str, float] | None = None) -> str:
    """Markdown built from `target_table` (and `oracle_gaps`): which metrics meet the target, if any,
    and, where the oracle gap is not positive, why none can."""
    rule = (
        f"AUROC ≥ {TARGET_AUROC:g} and ≥ {TARGET_RECOVERY:.0%} of the oracle gap recovered, "
        f"in both regimes, on seed means"
    )
    if table.empty:
        return f"_No detector results in this sweep: the target ({rule}) cannot be checked._"
    met = table[table["meets"]]
    if met.empty:
        scored = table.dropna(subset=["margin"])
        closest = ""
        if len(scored):
            best = scored.loc[scored["margin"].idxmax()]
            closest = f"; the closest is {best['metric']} ({best['family']}), margin {best['margin']:.3g}"
        text = f"**No metric meets the target** ({rule}) among the {len(table)} in this sweep{closest}."
        worst = table[[f"AUROC {r}" for r in REGIMES]].min(axis=1)
        if worst.notna().any():
            best = table.loc[worst.idxmax()]
            both = int((worst >= TARGET_AUROC).sum())
            text += (
                f" Detection alone (AUROC ≥ {TARGET_AUROC:g} in both regimes): {both} metric(s); the best "
                f"worst-regime AUROC is {worst.max():.3f}, {best['metric']} ({best['family']})."
            )
    else:
        names = ", ".join(
            f"{r['metric']} ({r['family']}, CI verdict: {r['verdict']})" for _, r in met.iterrows()
        )
        text = f"**{len(met)} of {len(table)} metrics meet the target** ({rule}): {names}."
    for regime, gap in (gaps or {}).items():
        if np.isfinite(gap) and gap <= 0:
            text += (
                f" On {regime} the oracle does not beat no curation (gap {gap:+.1f} points): there is no "
                "gap to recover, so the downstream half of the target cannot be met there."
            )
    return text
