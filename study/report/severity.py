"""The severity study's tables: detection AUROC of each metric against each injector's strength.

Computed from a sweep's saved results with the same seed bootstrap as the paper's tables
(`study.report.bootstrap`); nothing here simulates or trains.
"""

from __future__ import annotations

import re
from dataclasses import asdict

import numpy as np
import pandas as pd

from study.data.defects import INJECTORS, DefectParams
from study.metrics import DETECTORS, LABELS, PAPER_DETECTORS
from study.pipeline.config import experiment_grid
from study.pipeline.variant import variant_keys
from study.report.bootstrap import BOOT_SEED, N_BOOT, mean_ci

SOLID = 0.9  # a detector "holds up" over a severity sweep if its AUROC CI stays above this everywhere


def severity_results(results: pd.DataFrame) -> pd.DataFrame:
    """The severity sweep's jobs: detect-stage jobs of one injector alone, varying only `defects.*`."""

    def pure(variant: str) -> bool:
        return all(k == "stage" or k.startswith("defects.") for k in variant_keys(variant))

    detect = results["stage"].fillna("full") == "detect" if "stage" in results else False
    keep = results["variant"].fillna("").map(pure) & detect & results["regime"].isin(INJECTORS)
    return results[keep].reset_index(drop=True)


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
            mean, lo, hi = mean_ci(values, n_boot, seed)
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
    grid = experiment_grid("severity")
    levels = grid["severity"]  # its `glob(*)`: every conf/severity option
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
