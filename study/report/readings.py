"""The readings chapter's tables: each reading's detection entries beside the paper's, what each
choice moves, what no reading reaches, and the claims under each reading.

Reads what `python -m study.fit` wrote under `<outputs>/fit/` and the sweep's results; computes
nothing new, so the page shows exactly the fit's numbers.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from study.metrics import LABELS
from study.pipeline.reading import OURS
from study.pipeline.variant import variant_name

FIT_DIR = "fit"
SOURCES_FILE = "job_sources.csv"  # written by `python -m study.fit.shared --outputs` (make readings)
FILES = ("residuals", "option_effects", "unreachable", "conflicts", "fit_entries")


def fit_outputs(outputs: Path) -> dict[str, pd.DataFrame] | None:
    """The fit's tables by name, or None when `python -m study.fit` has not run into `outputs`."""
    folder = Path(outputs) / FIT_DIR
    if not all((folder / f"{name}.csv").exists() for name in FILES):
        return None
    return {name: pd.read_csv(folder / f"{name}.csv") for name in FILES}


def entry_table(residuals: pd.DataFrame) -> pd.DataFrame:
    """Rows = the 14 entries (paper order); per reading its held-out mean +- sd and residual CI."""
    rows = {}
    for (regime, metric), part in residuals.groupby(["regime", "metric"], sort=False):
        row = {"paper": f"{part['paper'].iloc[0]:.3f}"}
        for _, r in part.iterrows():
            mark = "✓" if r["within"] else "✗"
            ci = f"[{r['ci_low']:+.3f}, {r['ci_high']:+.3f}]"
            row[r["reading"]] = f"{r['mean']:.3f} ± {r['sd']:.3f} ({r['residual']:+.3f} {ci}) {mark}"
        rows[(regime, LABELS.get(metric, metric))] = row
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index = [f"{regime}: {metric}" for regime, metric in table.index]
    return table


def within_counts(residuals: pd.DataFrame) -> pd.Series:
    """Entries within the tolerance per reading, of 14, held out."""
    return residuals.groupby("reading", sort=False)["within"].sum().astype(int)


def biggest_moves(effects: pd.DataFrame, n: int = 12) -> pd.DataFrame:
    """The single choices that move an entry most from ours (fit seeds), largest first."""
    ours = effects[effects["option"] == "ours"].groupby(["regime", "metric"])["fit_mean"].first()
    moved = effects[effects["option"] != "ours"].copy()
    moved["ours"] = [ours[(r, m)] for r, m in zip(moved["regime"], moved["metric"], strict=True)]
    moved["change"] = moved["fit_mean"] - moved["ours"]
    moved = moved[moved["change"].abs() > 1e-9]
    top = moved.reindex(moved["change"].abs().sort_values(ascending=False).index).head(n)
    top["metric"] = top["metric"].map(lambda m: LABELS.get(m, m))
    return top[["choice", "option", "regime", "metric", "ours", "fit_mean", "paper", "change"]].reset_index(
        drop=True
    )


def testbed_sentence(fit: dict[str, pd.DataFrame], tolerance: float = 0.05) -> str:
    """What the paper's numbers need from a testbed, from the entries no reading reaches and the
    pairs that no single reading satisfies together."""
    unreachable, conflicts = fit["unreachable"], fit["conflicts"]
    if unreachable.empty and conflicts.empty:
        return (
            f"Every entry of Tables I-II is within ±{tolerance:g} under one reading: the paper's detection "
            "numbers need nothing of the testbed that these options do not give."
        )
    parts = []
    if not unreachable.empty:
        items = ", ".join(
            f"{r.regime} {LABELS.get(r.metric, r.metric)} (paper {r.paper:.3f}, closest {r.closest:.3f})"
            for r in unreachable.itertuples()
        )
        parts.append(f"no reading of the metrics or injectors searched reaches {items}")
    if not conflicts.empty:
        pairs = "; ".join(f"{r.entry_a} with {r.entry_b}" for r in conflicts.itertuples())
        parts.append(f"these pairs are each reachable but never under one reading: {pairs}")
    return (
        "On this testbed " + "; and ".join(parts) + ". Those numbers need something of the testbed itself "
        "(how defective demos differ from clean ones in the simulator: the placement range, the idle tail, "
        "the noise model), not of how a metric is read."
    )


def job_sources(outputs: Path) -> pd.DataFrame | None:
    """(reading, condition, source): whose job each reading's job is, or None before `make readings`."""
    path = Path(outputs) / FIT_DIR / SOURCES_FILE
    return pd.read_csv(path) if path.exists() else None


def reading_variant(reading: str) -> str:
    """The job-folder variant of a reading's jobs ("" for the default reading)."""
    return "" if reading == OURS else variant_name({"reading": reading})


def with_shared_jobs(results: pd.DataFrame, sources: pd.DataFrame | None) -> pd.DataFrame:
    """`results` plus, for each reading whose job for a condition computes what an earlier reading's
    does (`study.fit.shared`), that reading's rows under its own variant, where it has none of its own:
    the jobs that `make readings` ran once, counted for every reading they stand for."""
    if sources is None or results.empty:
        return results
    have = set(zip(results["variant"], results["metric"], results["regime"], results["seed"], strict=True))
    copies = []
    for row in sources[sources["source"] != sources["reading"]].itertuples():
        source = results[
            (results["variant"] == reading_variant(row.source)) & (results["metric"] == row.condition)
        ]
        target = reading_variant(row.reading)
        keys = zip(source["metric"], source["regime"], source["seed"], strict=True)
        keep = [(target, *key) not in have for key in keys]
        copies.append(source[keep].assign(variant=target, reading=row.reading))
    return pd.concat([results, *copies], ignore_index=True)
