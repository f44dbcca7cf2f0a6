"""One metric's scorecard: its detection and downstream numbers beside the study's metrics.

    python -m study.report.scorecard --metric jerk [--outputs outputs] [--scale smoke]

From the sweep's results table: per regime (and per `reading`, `testbed` and `policy` where
the table has those columns, and per variant where there are several), every metric's
detection AUROC and success (%) with 95% bootstrap CIs over seeds (`study.report.bootstrap`),
its share of the oracle-vs-no-curation gap recovered, and its rank among the metrics (1 = best;
the rank's CI from the same resamples). Only the seeds the named metric ran are used, so every
comparison is paired by seed. From the audits of a user's dataset (`python -m study.audit`):
per dataset the named metric was audited on, every audited metric's AUROC against the dataset's
labels with a bootstrap CI over episodes, its rank, and how much its keep-list agrees with the
named metric's. Writes `<outputs>/scorecard/<metric>/scorecard.md`, `study.csv` and `audit.csv`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from study.atomic import write_text
from study.cli import one_line_errors
from study.metrics import LABELS, METRICS, NO_CURATION, ORACLE, family_of
from study.pipeline import layout
from study.pipeline.config import CONF, project_path
from study.report.bootstrap import BOOT_SEED, N_BOOT, ci, gap_recovered, resampled_means
from study.report.results import load_results, results_table, stale_note

AXES = ("reading", "testbed", "policy")  # sweep axes, grouped by where the results table has them
SPLITS = ("variant", "stage")  # further splits, shown only where a table holds more than one value
REFERENCES = (ORACLE, NO_CURATION)
QUANTITIES = ("auroc", "success")
CHUNK = 250  # bootstrap resamples of an audit's AUROC computed at once (memory: CHUNK x episodes)
MIN_BOOT = 100  # fewer resamples than this give no 95% interval worth printing


class ScorecardError(ValueError):
    """Nothing to score: the metric ran in no job and no audit of this outputs folder."""


def label_of(metric: str) -> str:
    return LABELS.get(metric, metric)


def kind_of(metric: str) -> str:
    """The study's family of a metric it knows; "user" for a metric from outside the study."""
    return family_of(metric) if metric in METRICS or metric in REFERENCES else "user"


def group_columns(results: pd.DataFrame) -> list[str]:
    """regime, the sweep axes the table has, and the splits it holds several values of."""
    splits = [c for c in SPLITS if c in results and results[c].fillna("").nunique() > 1]
    return ["regime", *(a for a in AXES if a in results), *splits]


def _ordered(metrics: set[str], target: str) -> list[str]:
    """The study's metrics in registry order, other metrics by name, the target among them, refs last."""
    known = [m for m in METRICS if m in metrics]
    other = sorted(metrics - set(METRICS) - set(REFERENCES))
    return [*known, *other, *(m for m in REFERENCES if m in metrics)]


def _ranks(values: np.ndarray) -> np.ndarray:
    """Rank of each column along the last axis, 1 = highest; NaN stays NaN (ties share the best)."""
    frame = pd.DataFrame(np.atleast_2d(values))
    return frame.rank(axis=1, ascending=False, method="min").to_numpy()


def _group_rows(group: pd.DataFrame, target: str, n_boot: int) -> list[dict[str, object]]:
    """One row per metric of one group, restricted to the seeds the target ran there."""
    seeds = set(group.loc[group["metric"] == target, "seed"].dropna().astype(int))
    group = group[group["seed"].isin(seeds)]
    regime = str(group["regime"].iloc[0])
    point, boot = resampled_means(group, n_boot=n_boot, seed=BOOT_SEED)
    metrics = _ordered(set(group["metric"]), target)
    detectors = [m for m in metrics if m not in REFERENCES]
    n_seeds = group.groupby("metric")["seed"].nunique()
    rows = {
        m: {"metric": m, "label": label_of(m), "family": kind_of(m), "n_seeds": int(n_seeds[m])}
        for m in metrics
    }
    for q in QUANTITIES:
        point_ranks = _ranks(np.array([point(q, regime, m)[0] for m in detectors]))[0]
        boot_ranks = _ranks(np.column_stack([boot(q, regime, m) for m in detectors]))
        for j, m in enumerate(detectors):
            low, high = ci(boot_ranks[:, j])
            rows[m] |= {f"{q}_rank": point_ranks[j], f"{q}_rank_low": low, f"{q}_rank_high": high}
        for m in metrics:
            low, high = ci(boot(q, regime, m))
            rows[m] |= {q: float(point(q, regime, m)[0]), f"{q}_low": low, f"{q}_high": high}
    for m in detectors:
        low, high = ci(gap_recovered(boot, regime, m))
        rows[m] |= {"gap": float(gap_recovered(point, regime, m)[0]), "gap_low": low, "gap_high": high}
    for m in metrics:
        rows[m]["n_detectors"] = len(detectors)
    return list(rows.values())


def study_table(results: pd.DataFrame, target: str, n_boot: int = N_BOOT) -> pd.DataFrame:
    """Every metric of every group the target ran in, with CIs and ranks (see the module docstring)."""
    if results.empty or target not in set(results["metric"]):
        return pd.DataFrame()
    keys = group_columns(results)
    frames = []
    data = results.assign(**{k: results[k].fillna("") for k in keys if k != "regime"})
    for values, group in data.groupby(keys, sort=True):
        if target not in set(group["metric"]):
            continue
        named = dict(zip(keys, values if isinstance(values, tuple) else (values,), strict=True))
        frames.append(pd.DataFrame(_group_rows(group, target, n_boot)).assign(**named))
    table = pd.concat(frames, ignore_index=True)
    return table[[*keys, *(c for c in table if c not in keys)]]


def _auroc_resamples(scores: np.ndarray, good: np.ndarray, n_boot: int, seed: int) -> np.ndarray:
    """AUROC of good vs bad episodes for `n_boot` resamples, good and bad resampled apart."""
    rng = np.random.default_rng(seed)
    pos, neg = scores[good], scores[~good]
    out = np.empty(n_boot)
    for start in range(0, n_boot, CHUNK):
        b = min(CHUNK, n_boot - start)
        drawn = np.hstack(
            [pos[rng.integers(0, len(pos), (b, len(pos)))], neg[rng.integers(0, len(neg), (b, len(neg)))]]
        )
        ranks = pd.DataFrame(drawn).rank(axis=1, method="average").to_numpy()
        u = ranks[:, : len(pos)].sum(axis=1) - len(pos) * (len(pos) + 1) / 2
        out[start : start + b] = u / (len(pos) * len(neg))
    return out


def _audit_row(folder: Path, target_kept: set[str], n_boot: int) -> dict[str, object]:
    audit = json.loads((folder / layout.AUDIT_RESULT).read_text())
    scores = pd.read_csv(folder / layout.SCORES, dtype={"episode_id": str, "label": str})
    kept = set(scores.loc[scores["kept"], "episode_id"])
    row: dict[str, object] = {
        "metric": audit["metric"],
        "label": label_of(audit["metric"]),
        "family": kind_of(audit["metric"]),
        "n_episodes": len(scores),
        "n_kept": len(kept),
        "keep_overlap": len(kept & target_kept) / len(kept | target_kept) if kept | target_kept else np.nan,
        "auroc": np.nan,
        "auroc_low": np.nan,
        "auroc_high": np.nan,
    }
    detection = audit.get("detection")
    if detection and "label" in scores:
        labelled = scores[scores["label"].notna() & (scores["label"] != "")]
        good = labelled["label"].isin(detection["positive"]).to_numpy()
        if good.any() and not good.all():
            boot = _auroc_resamples(labelled["score"].to_numpy(float), good, n_boot, BOOT_SEED)
            row["auroc"] = float(detection["auroc"])
            row["auroc_low"], row["auroc_high"] = ci(boot)
            row["n_labelled"] = len(labelled)
    return row


def audit_table(outputs: Path, target: str, n_boot: int = N_BOOT) -> pd.DataFrame:
    """Every metric audited on each dataset the target was audited on (see the module docstring)."""
    rows = []
    for result in sorted((Path(outputs) / layout.AUDIT).glob(f"*/{target}/{layout.AUDIT_RESULT}")):
        dataset = result.parent.parent
        target_scores = pd.read_csv(result.parent / layout.SCORES, dtype={"episode_id": str})
        target_kept = set(target_scores.loc[target_scores["kept"], "episode_id"])
        found = sorted(p.parent for p in dataset.glob(f"*/{layout.AUDIT_RESULT}"))
        group = [
            _audit_row(folder, target_kept, n_boot) for folder in found if (folder / layout.SCORES).exists()
        ]
        frame = pd.DataFrame(group).assign(dataset=dataset.name)
        frame["auroc_rank"] = frame["auroc"].rank(ascending=False, method="min")
        frame["n_detectors"] = int(frame["auroc"].notna().sum())
        rows.append(frame)
    if not rows:
        return pd.DataFrame()
    table = pd.concat(rows, ignore_index=True)
    return table[["dataset", *(c for c in table if c != "dataset")]]


def _interval(value: float, low: float, high: float, digits: int) -> str:
    if not np.isfinite(value):
        return "—"
    return f"{value:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def _rank(row: pd.Series, quantity: str) -> str:
    rank = row.get(f"{quantity}_rank", np.nan)
    if not np.isfinite(rank):
        return "—"
    low, high = row[f"{quantity}_rank_low"], row[f"{quantity}_rank_high"]
    spread = f" ({low:.0f}–{high:.0f})" if np.isfinite(low) and (low, high) != (rank, rank) else ""
    return f"{rank:.0f} of {row['n_detectors']}{spread}"


def _markdown_table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + [
        "| " + " | ".join(r) + " |" for r in rows
    ]


def _bold_if(text: str, bold: bool) -> str:
    return f"**{text}**" if bold else text


def study_markdown(table: pd.DataFrame, target: str) -> list[str]:
    keys = [c for c in ("regime", *AXES, *SPLITS) if c in table]
    lines = []
    for values, group in table.groupby(keys, sort=False):
        values = values if isinstance(values, tuple) else (values,)
        title = ", ".join(f"{k} `{v}`" for k, v in zip(keys, values, strict=True) if v != "")
        header = ["metric", "family", "AUROC [95% CI]", "AUROC rank", "success % [95% CI]", "success rank"]
        rows = [
            [
                _bold_if(str(r["label"]), r["metric"] == target),
                str(r["family"]),
                _interval(r["auroc"], r["auroc_low"], r["auroc_high"], 3),
                _rank(r, "auroc"),
                _interval(r["success"], r["success_low"], r["success_high"], 1),
                _rank(r, "success"),
                _interval(r.get("gap", np.nan), r.get("gap_low", np.nan), r.get("gap_high", np.nan), 2),
                str(r["n_seeds"]),
            ]
            for _, r in group.iterrows()
        ]
        lines += [f"### {title}", "", *_markdown_table([*header, "gap recovered", "seeds"], rows), ""]
    return lines


def audit_markdown(table: pd.DataFrame, target: str) -> list[str]:
    lines = []
    for dataset, group in table.groupby("dataset", sort=True):
        header = [
            "metric",
            "family",
            "AUROC [95% CI]",
            "AUROC rank",
            "kept",
            f"keep-list overlap with {target}",
        ]
        rows = [
            [
                _bold_if(str(r["label"]), r["metric"] == target),
                str(r["family"]),
                _interval(r["auroc"], r["auroc_low"], r["auroc_high"], 3),
                "—" if not np.isfinite(r["auroc_rank"]) else f"{r['auroc_rank']:.0f} of {r['n_detectors']}",
                f"{r['n_kept']} of {r['n_episodes']}",
                f"{r['keep_overlap']:.2f}",
            ]
            for _, r in group.iterrows()
        ]
        lines += [f"### dataset `{dataset}`", "", *_markdown_table(header, rows), ""]
    return lines


def scorecard_markdown(
    target: str, study: pd.DataFrame, audit: pd.DataFrame, scale: str | None, n_boot: int = N_BOOT
) -> str:
    lines = [f"# Scorecard: {label_of(target)} (`{target}`)", ""]
    if not study.empty:
        lines += [
            f"## The study's sweep (scale `{scale}`)",
            "",
            f"Mean over the seeds {target} ran, 95% CIs from {n_boot} bootstrap resamples of those seeds "
            "(paired across metrics); rank 1 = best of the curation metrics (oracle and no curation are "
            "references, not ranked), its CI in brackets; gap recovered = (metric − none) / (oracle − none).",
            "",
            *study_markdown(study, target),
        ]
    if not audit.empty:
        lines += [
            "## Audits of your datasets",
            "",
            f"AUROC against the dataset's labels (good = its positive labels), 95% CI from {n_boot} "
            "bootstrap resamples of the good and the other labelled episodes apart; keep overlap = "
            f"|kept ∩ kept by {target}| / |kept ∪ kept by {target}|.",
            "",
            *audit_markdown(audit, target),
        ]
    return "\n".join(lines)


def _scales(outputs: Path, target: str) -> list[str]:
    """The scales the target ran at, most jobs first (from the results table, else the job folders)."""
    table = results_table(outputs)
    if table is None or table.empty or "metric" not in table:
        return []
    return [str(s) for s in table.loc[table["metric"] == target, "scale"].value_counts().index]


def build(outputs: Path, target: str, scale: str | None = None, n_boot: int = N_BOOT) -> dict[str, Path]:
    """Compute both tables and write them; nothing is written unless the metric has numbers."""
    scale = scale or next(iter(_scales(outputs, target)), None)
    results = load_results(outputs, scale=scale, variant=None)
    study = study_table(results, target, n_boot)
    audit = audit_table(outputs, target, n_boot)
    if study.empty and audit.empty:
        ran = sorted(set(results["metric"].dropna()))
        raise ScorecardError(
            f"metric {target!r} has no finished job in {layout.results_path(outputs)} and no audit under "
            f"{Path(outputs) / layout.AUDIT}; run `python -m study.run -m metric={target} ...` (and "
            f"`python -m study.aggregate`) or `python -m study.audit metric={target} ...` first"
            + (f"; metrics found: {', '.join(ran)}" if ran else "")
        )
    folder = layout.scorecard_dir(outputs, target)
    written = {"markdown": folder / "scorecard.md"}
    text = scorecard_markdown(target, study, audit, scale, n_boot)
    for name, table in (("study", study), ("audit", audit)):
        if not table.empty:
            written[name] = folder / f"{name}.csv"
            write_text(written[name], table.to_csv(index=False))
    write_text(written["markdown"], text + "\n")
    return written


@one_line_errors("study.report.scorecard")
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--metric", required=True, help="the metric's name (its YAML's `name:`)")
    parser.add_argument(
        "--outputs", default="outputs", help="outputs folder (relative: from the project root)"
    )
    parser.add_argument(
        "--scale", default=None, help="the sweep's scale; default: the one the metric ran most"
    )
    parser.add_argument("--n-boot", type=int, default=N_BOOT, help=f"bootstrap resamples (>= {MIN_BOOT})")
    args = parser.parse_args(argv)
    if args.n_boot < MIN_BOOT:  # 0 gives [nan, nan], 1 a CI that can exclude its own point estimate
        parser.error(f"--n-boot {args.n_boot} is out of range: allowed integers >= {MIN_BOOT}")
    scales = sorted(p.stem for p in (CONF / "scale").glob("*.yaml"))
    if args.scale is not None and args.scale not in scales:
        parser.error(f"--scale {args.scale} is not a scale: allowed {' | '.join(scales)} (conf/scale/)")
    outputs = Path(project_path(args.outputs))
    if note := stale_note(outputs):
        print(f"scorecard: {note}", file=sys.stderr)
    try:
        written = build(outputs, args.metric, args.scale, args.n_boot)
    except ScorecardError as err:
        print(f"scorecard: {err}", file=sys.stderr)
        return 2
    print(Path(written["markdown"]).read_text())
    for name, path in written.items():
        print(f"{name}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
