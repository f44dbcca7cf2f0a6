"""Curation metrics on real operators: the JIGSAWS audits (`make jigsaws`), from their saved outputs.

    python -m study.report.jigsaws --outputs outputs   # prints; writes <outputs>/audit/jigsaws/summary.csv

Each (task, label) audit (`+audit_sweep=jigsaws`) saved every metric's score of every trial beside its
label and GRS. Per (task, label, metric) this module computes the AUROC (good = the positive labels)
and the Spearman of the score with the GRS, each with a 95% CI from a bootstrap over surgeons (a
surgeon's trials are drawn together: skill is constant per surgeon, so trials are not independent);
the Spearman within surgeon (a surgeon with several trials ranks them); the length-only baseline
(shorter = better, the `length` row); and each metric's length-controlled result: the AUROC within
length strata and the partial Spearman with the GRS given length. Where the label is constant per
surgeon (skill), the exact surgeon-permutation p of the AUROC is given: with 8 surgeons of whom 2
are experts there are only C(8, 2) = 28 ways to choose them, so p cannot go below 1/28.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from study.data.formats.jigsaws import TASKS, surgeon
from study.metrics import METRICS, OFFLINE_METRICS, PAPER_DETECTORS
from study.pipeline.layout import AUDIT_RESULT, CONFIG, SCORES, audit_dataset_dir
from study.report.headline import rewrite
from study.report.trial_stats import STATISTICS, auroc, permutation_p, statistics, surgeon_resamples

FOLDER = "jigsaws"  # <outputs>/audit/jigsaws/<Task>_<label>/ (conf/audit_sweep/jigsaws.yaml)
SUMMARY = "summary.csv"
LENGTH = "length baseline"  # minus the trial's frames: shorter = better
N_BOOT, BOOT_SEED = 1000, 0


@dataclass(frozen=True)
class Audit:
    """One (task, label) audit: its labelled trials, each metric's scores beside label, GRS and length."""

    task: str
    target: str  # skill | grs
    folder: Path
    trials: pd.DataFrame  # episode_id, surgeon, good, grs, frames, one column per metric
    metrics: tuple[str, ...]
    left_out: tuple[
        str, ...
    ]  # offline metrics this audit did not run (gripper timing, unless given a threshold)


def audits_dir(outputs: Path | str) -> Path:
    return audit_dataset_dir(Path(outputs), FOLDER)


def load_audits(outputs: Path | str) -> list[Audit]:
    """Every finished JIGSAWS audit under `outputs`, in task then label order."""
    found = [load_audit(p.parent) for p in sorted(audits_dir(outputs).glob(f"*/{AUDIT_RESULT}"))]
    order = {t: i for i, t in enumerate(TASKS)}
    return sorted(found, key=lambda a: (order.get(a.task, len(order)), a.target))


def load_audit(folder: Path) -> Audit:
    """One audit folder: audit.json, config.yaml and scores.csv (metric=all: a column per metric)."""
    result = json.loads((folder / AUDIT_RESULT).read_text())
    cfg = OmegaConf.load(folder / CONFIG)
    metrics = tuple(result["metrics"])
    if "length" not in metrics or result["per_metric"]["length"]["metric_params"].get("kind") != "steps":
        raise ValueError(
            f"{folder}: the length baseline reads metric length (kind=steps), which this audit lacks"
        )
    scores = pd.read_csv(folder / SCORES, dtype={"episode_id": str, "label": str}, keep_default_na=False)
    labelled = scores[scores["label"] != ""].copy()
    positive = result["per_metric"][metrics[0]]["detection"]["positive"]
    trials = pd.DataFrame(
        {
            "episode_id": labelled["episode_id"],
            "surgeon": [surgeon(i) for i in labelled["episode_id"]],
            "label": labelled["label"],
            "good": labelled["label"].isin(positive),
            "grs": pd.to_numeric(labelled["grs"]),
            "frames": labelled["length"].astype(float),
        }
    )
    for m in metrics:
        trials[m] = labelled[m].astype(float)
    trials[LENGTH] = -trials["frames"]
    return Audit(
        task=str(cfg.dataset.jigsaws_task),
        target=str(cfg.dataset.labels.target),
        folder=folder,
        trials=trials.reset_index(drop=True),
        metrics=(*metrics, LENGTH),
        left_out=tuple(m for m in OFFLINE_METRICS if m not in metrics),
    )


# ---------------------------------------------------------------- statistics of one sample


def audit_table(audit: Audit, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Per metric (and the length baseline): each statistic, its 95% CI over surgeons, its difference from
    the length baseline with that difference's CI (paired: the same resamples), and the permutation p."""
    t = audit.trials
    point = {m: statistics(t, m) for m in audit.metrics}
    draws = {m: [] for m in audit.metrics}
    for rows in surgeon_resamples(t, n_boot, seed):
        sample = t.iloc[rows]
        for m in audit.metrics:
            draws[m].append(statistics(sample, m))
    frames = {m: pd.DataFrame(d) for m, d in draws.items()}
    out = []
    for m in audit.metrics:
        row = {"task": audit.task, "label": audit.target, "metric": m, "family": _family(m)}
        row |= {"n_trials": len(t), "n_good": int(t["good"].sum()), "n_surgeons": t["surgeon"].nunique()}
        for stat in STATISTICS:
            row[stat] = point[m][stat]
            row[f"{stat}_low"], row[f"{stat}_high"] = _ci(frames[m][stat])
            if m != LENGTH:
                difference = frames[m][stat] - frames[LENGTH][stat]
                row[f"{stat}_vs_length"] = point[m][stat] - point[LENGTH][stat]
                row[f"{stat}_vs_length_low"], row[f"{stat}_vs_length_high"] = _ci(difference)
        perm = permutation_p(t, m)
        row["perm_p"], row["perm_floor"] = perm if perm is not None else (np.nan, np.nan)
        out.append(row)
    return pd.DataFrame(out)


def _ci(values: pd.Series) -> tuple[float, float]:
    finite = values.dropna().to_numpy()
    if len(finite) < 0.5 * len(values) or len(finite) == 0:  # undefined in most resamples: no interval
        return float("nan"), float("nan")
    low, high = np.percentile(finite, [2.5, 97.5])
    return float(low), float(high)


def _family(metric: str) -> str:
    return "length" if metric == LENGTH else str(getattr(METRICS.get(metric), "family", "other"))


def summary(outputs: Path | str, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Every audit's table, one row per (task, label, metric)."""
    tables = [audit_table(a, n_boot, seed) for a in load_audits(outputs)]
    return pd.concat(tables, ignore_index=True) if tables else pd.DataFrame()


# ---------------------------------------------------------------- the paper's conclusions, on real operators


def family_gap(audit: Audit, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> dict[str, float]:
    """Mean AUROC of the paper's state-aware metrics minus that of its action-only ones, CI over surgeons."""
    paper = [m for m in audit.metrics if m in PAPER_DETECTORS]
    state = [m for m in paper if _family(m) == "state-aware"]
    action = [m for m in paper if _family(m) == "action-only"]

    def gap(t: pd.DataFrame) -> float:
        good = t["good"].to_numpy()
        state_mean = np.mean([auroc(t[m].to_numpy(dtype=float), good) for m in state])
        return float(state_mean - np.mean([auroc(t[m].to_numpy(dtype=float), good) for m in action]))

    draws = pd.Series([gap(audit.trials.iloc[r]) for r in surgeon_resamples(audit.trials, n_boot, seed)])
    low, high = _ci(draws)
    return {"task": audit.task, "label": audit.target, "gap": gap(audit.trials), "low": low, "high": high}


def family_gaps(audits: list[Audit], n_boot: int = N_BOOT) -> pd.DataFrame:
    return pd.DataFrame(
        [family_gap(a, n_boot) for a in audits], columns=["task", "label", "gap", "low", "high"]
    )


def side(low: float, high: float) -> str:
    """A difference's verdict from its CI: above 0, below 0, or inconclusive (or undefined)."""
    if np.isnan(low):
        return "undefined"
    return "above" if low > 0 else "below" if high < 0 else "inconclusive"


def load_summary(outputs: Path | str, n_boot: int = N_BOOT) -> pd.DataFrame:
    """summary.csv where it is newer than every audit's scores, else the summary computed afresh."""
    saved, scores = audits_dir(outputs) / SUMMARY, list(audits_dir(outputs).glob(f"*/{SCORES}"))
    if saved.is_file() and scores and all(saved.stat().st_mtime >= p.stat().st_mtime for p in scores):
        table = pd.read_csv(saved)
        if set(table["task"] + "_" + table["label"]) == {p.parent.name for p in scores}:
            return table
    return summary(outputs, n_boot)


def data_note(outputs: Path | str, audits: list[Audit], root: str | None) -> str:
    """What the chapter found: the audits and their trials, or in two sentences what it needs."""
    if not audits:
        given = f" (`JIGSAWS_ROOT` is {root}, but nothing is under {audits_dir(outputs)} yet)" if root else ""
        return (
            f"**No JIGSAWS audits in this sweep**{given}: this chapter needs a JIGSAWS root audited by "
            "`make jigsaws JIGSAWS_ROOT=<root> OUT=<outputs>` (three tasks, both labels, every offline "
            "metric; docs/jigsaws.md). The data are JIGSAWS (Gao et al. 2014), from the Johns Hopkins "
            "CIRL release or its GitHub mirror CodeRahman/JIGSAWS-DATA, licensed for academic research "
            "only and never shipped with this project."
        )
    parts = [
        f"{a.task} ({a.target}): {len(a.trials)} labelled trials of {a.trials['surgeon'].nunique()} "
        f"surgeons, {int(a.trials['good'].sum())} good"
        for a in audits
    ]
    left = sorted({m for a in audits for m in a.left_out})
    return (
        f"{len(audits)} audits under {audits_dir(outputs)}: "
        + "; ".join(parts)
        + "."
        + (f" Not run: {', '.join(left)} (see the sweep config)." if left else "")
    )


def conclusions(table: pd.DataFrame, gaps: pd.DataFrame) -> list[str]:
    """The paper's three conclusions as they carry over to real operators, each with the CIs deciding it."""
    lines = []
    verdicts = [side(r.low, r.high) for r in gaps.itertuples()]
    cells = "; ".join(f"{r.task} {r.label} {interval(r.gap, r.low, r.high)}" for r in gaps.itertuples())
    lines.append(
        f"**Do state-aware metrics beat action-only ones?** Mean AUROC of the paper's state-aware metrics "
        f"minus its action-only ones, 95% CI over surgeons: {cells}. Above 0 in {verdicts.count('above')} "
        f"of {len(verdicts)} (task, label) cells, below 0 in {verdicts.count('below')}, "
        f"inconclusive in {verdicts.count('inconclusive')}."
    )
    rows = table[table["metric"] != LENGTH]
    for stat, name in (("auroc", "AUROC"), ("spearman_grs", "Spearman with GRS")):
        beating = rows[rows[f"{stat}_vs_length_low"] > 0]
        below = rows[rows[f"{stat}_vs_length_high"] < 0]
        key = f"{stat}_vs_length"
        listed = ", ".join(
            f"{r['metric']} ({r['task']} {r['label']}: {interval(r[key], r[key + '_low'], r[key + '_high'])})"
            for _, r in beating.iterrows()
        )
        lines.append(
            f"**Does any metric beat length ({name})?** The length baseline (shorter = better) is beaten, "
            f"the CI of the paired difference above 0, in {len(beating)} of {len(rows)} (task, label, "
            f"metric) cells{': ' + listed if listed else ''}; it beats the metric in {len(below)}."
        )
    every = everywhere(table)
    for label, cell in every.groupby("label", sort=False):
        held = cell[cell["all_tasks"]]["metric"].tolist()
        best = cell.sort_values("auroc_above_half", ascending=False).iloc[0]
        ranked = cell[cell["spearman_above_zero"] == len(TASKS)]["metric"].tolist()
        top = cell.sort_values("spearman_above_zero", ascending=False).iloc[0]
        lines.append(
            f"**Does any metric rank better trials higher on all three tasks ({label})?** "
            + (
                f"By AUROC, yes: {', '.join(held)} (CI above 0.5 on each)."
                if held
                else f"By AUROC, no: none has its CI above 0.5 on all three; the most is "
                f"{best['auroc_above_half']} of {best['tasks']} ({best['metric']})."
            )
            + (
                f" By Spearman with GRS, yes: {', '.join(ranked)} (CI above 0 on each)."
                if ranked
                else f" By Spearman with GRS, no: the most is {top['spearman_above_zero']} of "
                f"{top['tasks']} ({top['metric']})."
            )
        )
    floor = table["perm_floor"].dropna()
    if not floor.empty:
        p = table.dropna(subset=["perm_p"]).sort_values("perm_p").iloc[0]
        lines.append(
            f"**Surgeons, not trials, are the unit.** With skill constant per surgeon, the exact "
            f"surgeon-permutation p of an AUROC cannot go below {floor.min():.3f} (1 in "
            f"{round(1 / floor.min())} ways to choose the good surgeons); the smallest measured is "
            f"{p['perm_p']:.3f} ({p['metric']}, {p['task']} {p['label']})."
        )
    return lines


def beats_length(table: pd.DataFrame, stat: str = "auroc") -> pd.DataFrame:
    """The rows whose `stat` minus the length baseline's has a CI above 0."""
    return table[table[f"{stat}_vs_length_low"] > 0]


def everywhere(table: pd.DataFrame) -> pd.DataFrame:
    """Per (label, metric): whether the metric ranks better trials higher on every task (AUROC CI above 0.5
    and Spearman-with-GRS CI above 0 on each), and on how many tasks each holds."""
    rows = []
    for (label, metric), cell in table.groupby(["label", "metric"], sort=False):
        auroc_ok = int((cell["auroc_low"] > 0.5).sum())
        spearman_ok = int((cell["spearman_grs_low"] > 0).sum())
        rows.append(
            {"label": label, "metric": metric, "tasks": len(cell), "auroc_above_half": auroc_ok}
            | {"spearman_above_zero": spearman_ok, "all_tasks": bool(len(cell) == len(TASKS) == auroc_ok)}
        )
    return pd.DataFrame(rows)


def interval(value: float, low: float, high: float, digits: int = 2) -> str:
    """`0.71 [0.55, 0.86]`, or the value alone where the CI is undefined, or `—`."""
    if np.isnan(value):
        return "—"
    return f"{value:.{digits}f}" + ("" if np.isnan(low) else f" [{low:.{digits}f}, {high:.{digits}f}]")


def shown(table: pd.DataFrame) -> pd.DataFrame:
    """The page's table of one (task, label): each statistic with its CI, as text."""
    out = pd.DataFrame({"metric": table["metric"], "family": table["family"]})
    names = {
        "auroc": "AUROC",
        "auroc_vs_length": "AUROC - length",
        "matched_auroc": "length-matched AUROC",
        "spearman_grs": "Spearman with GRS",
        "partial_spearman": "partial Spearman | length",
        "within_surgeon": "within-surgeon Spearman",
    }
    for key, name in names.items():
        out[name] = [interval(r[key], r[f"{key}_low"], r[f"{key}_high"]) for _, r in table.iterrows()]
    return out.set_index("metric")


README_START, README_END = "<!-- jigsaws:start -->", "<!-- jigsaws:end -->"


def readme_block(table: pd.DataFrame) -> str:
    """The README's lines on real operators, from the summary: metrics that beat length, length alone."""
    cells = table[table["metric"] != LENGTH]
    beating = beats_length(table)
    alone = table[(table["metric"] == LENGTH) & (table["label"] == "skill")]
    baseline = ", ".join(
        f"{r.task} {interval(r.auroc, r.auroc_low, r.auroc_high)}" for r in alone.itertuples()
    )
    every = everywhere(cells)
    return "\n".join(
        [
            f"JIGSAWS, {len(set(cells['task']))} tasks x {{skill, GRS}} (95% CIs over surgeons): "
            f"{len(beating)} of {len(cells)} (task, label, metric) cells beat the length baseline's AUROC; "
            f"length alone ranks experts first at AUROC {baseline}; "
            f"{int(every['all_tasks'].sum())} metrics rank better trials higher on all three tasks. "
            "Written by `make jigsaws` (page 13, docs/jigsaws.md).",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--outputs", default="outputs")
    parser.add_argument("--n-boot", type=int, default=N_BOOT)
    parser.add_argument("--readme", default=None, help="also rewrite this file's JIGSAWS lines (README.md)")
    args = parser.parse_args(argv)
    audits = load_audits(args.outputs)
    if not audits:
        raise SystemExit(
            f"no JIGSAWS audits under {audits_dir(args.outputs)}: "
            f"run `make jigsaws JIGSAWS_ROOT=<root> OUT={args.outputs}`"
        )
    table = pd.concat([audit_table(a, args.n_boot) for a in audits], ignore_index=True)
    table.to_csv(audits_dir(args.outputs) / SUMMARY, index=False)
    for (task, label), cell in table.groupby(["task", "label"], sort=False):
        print(
            f"== {task}, label {label}: {cell['n_trials'].iloc[0]} trials, {cell['n_good'].iloc[0]} good, "
            f"{cell['n_surgeons'].iloc[0]} surgeons"
        )
        print(shown(cell).to_string())
    for audit in audits:
        g = family_gap(audit, args.n_boot)
        print(
            f"{g['task']} {g['label']}: state-aware minus action-only AUROC "
            f"{interval(g['gap'], g['low'], g['high'])}"
        )
    beating = beats_length(table)
    print(
        "beat the length baseline's AUROC (CI of the difference above 0):",
        ", ".join(f"{r.metric} ({r.task}, {r.label})" for r in beating.itertuples()) or "none",
    )
    every = everywhere(table)
    print(
        "AUROC CI above 0.5 on all three tasks:",
        ", ".join(f"{r.metric} ({r.label})" for r in every[every["all_tasks"]].itertuples()) or "none",
    )
    print(f"summary written to {audits_dir(args.outputs) / SUMMARY}")
    if args.readme:
        text = Path(args.readme).read_text(encoding="utf-8")
        Path(args.readme).write_text(
            rewrite(text, readme_block(table), README_START, README_END), encoding="utf-8"
        )
        print(f"JIGSAWS lines in {args.readme} rewritten")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
