"""Episode length as a confound, from saved results: each metric's AUROC whole and truncated with CIs
over seeds, its Spearman with length, and the verdicts of C11 and C12 by the rules of
`docs/decisions.md` (episode length), written before `make length` ran.

    python -m study.report.length --outputs outputs
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf
from sklearn.metrics import roc_auc_score

from study.cli import one_line_errors
from study.data.demos import CLEAN
from study.metrics import PAPER_DETECTORS
from study.pipeline.config import CONF, default_choices
from study.pipeline.layout import SCORES
from study.report.bootstrap import BOOT_SEED, N_BOOT, mean_ci
from study.report.reference import FOLLOWUP

CLAIMS = {  # the follow-up's claims as this study tests them (docs/decisions.md, episode length)
    "C11": "success-ended demos, no length control: five or more of the paper's seven reach AUROC >= 0.95",
    "C12": "truncated, each metric C11 counted loses >= 0.1 AUROC",
    "C13": "the follow-up protocol: the best detector trains the worst curated policy",
}
# The follow-up's own seven swap length for gripper timing (its ensemble is another: ours stands in)
FOLLOWUP_SEVEN = ("smoothness", "entropy", "gripper_timing", "iforest", "ensemble", "knn", "alignment")
REACH, LOSS = 0.95, 0.1  # C11's AUROC bar, C12's least loss under truncation
HOLD_AT, FAIL_AT = 5, 3  # C11: five metrics reaching hold it, three missing fail it


def length_jobs(results: pd.DataFrame) -> pd.DataFrame:
    """The length study's detect jobs (success-ended demos), with `testbed` and `control` columns."""
    variant = results["variant"].fillna("").astype(str)
    detect = _column(results, "stage", "full") == "detect"
    jobs = results[variant.str.contains("episode_end=success") & detect].copy()
    jobs["testbed"] = _column(jobs, "testbed", default_choices()["testbed"]).astype(
        str
    )  # others: a variant key
    truncated = jobs["variant"].fillna("").astype(str).str.contains("length_control=truncate")
    jobs["control"] = np.where(truncated, "truncated", "whole")
    return jobs


def auroc_table(jobs: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Per (testbed, control, metric): seeds, mean AUROC and its CI, mean matched AUROC, Spearman, window."""
    rows = []
    for (testbed, control, metric), cell in jobs.groupby(["testbed", "control", "metric"]):
        mean, low, high = mean_ci(cell["auroc"].to_numpy(dtype=float), n_boot, seed)
        matched = mean_ci(cell["auroc_length_matched"].dropna().to_numpy(dtype=float), n_boot, seed)
        rows.append(
            {
                "testbed": testbed,
                "control": control,
                "metric": metric,
                "seeds": len(cell),
                "auroc": mean,
                "ci_low": low,
                "ci_high": high,
                "auroc_length_matched": matched[0],
                "matched_ci": _interval(matched),
                "length_spearman": cell["length_spearman"].astype(float).mean(),
                "truncate_t": cell["truncate_t"].astype(float).mean(),
                "honest_ceiling": cell["honest_ceiling"].astype(float).mean(),
            }
        )
    return pd.DataFrame(rows).set_index(["testbed", "control", "metric"])


def reaches(row: pd.Series) -> str:
    """C11 per metric: yes if its CI's lower end reaches the bar, no if its upper end misses it."""
    if row["ci_low"] >= REACH:
        return "yes"
    return "no" if row["ci_high"] < REACH else "inconclusive"


def c11(table: pd.DataFrame, testbed: str) -> dict[str, object]:
    """C11 on one testbed: which of the paper's seven reach AUROC >= 0.95 on whole success-ended demos."""
    whole = table.loc[(testbed, "whole")]
    per_metric = {m: reaches(whole.loc[m]) for m in PAPER_DETECTORS if m in whole.index}
    yes = [m for m, v in per_metric.items() if v == "yes"]
    no = [m for m, v in per_metric.items() if v == "no"]
    verdict = "yes" if len(yes) >= HOLD_AT else "no" if len(no) >= FAIL_AT else "inconclusive"
    far = [m for m in per_metric if abs(whole.loc[m, "auroc"] - 0.5) >= REACH - 0.5]  # the added view
    theirs = [m for m in FOLLOWUP_SEVEN if m in whole.index and reaches(whole.loc[m]) == "yes"]
    return {
        "verdict": verdict,
        "reaching": yes,
        "missing": no,
        "per_metric": per_metric,
        "far_from_chance": far,
        "followup_seven_reaching": theirs,
    }


def c12(jobs: pd.DataFrame, counted: list[str], testbed: str, n_boot: int = N_BOOT) -> dict[str, object]:
    """C12 on one testbed: each metric C11 counted loses >= 0.1 AUROC under truncation (paired by seed)."""
    if not counted:
        return {"verdict": "not applicable", "per_metric": {}}
    mine = jobs[jobs["testbed"] == testbed]
    wide = mine.pivot_table(index=["metric", "seed"], columns="control", values="auroc")
    per_metric = {}
    for metric in counted:
        loss = (wide.loc[metric, "whole"] - wide.loc[metric, "truncated"]).dropna().to_numpy()
        mean, low, high = mean_ci(loss, n_boot)
        per_metric[metric] = {"loss": mean, "ci": (low, high), "loses": bool(low >= LOSS)}
    verdict = "yes" if all(v["loses"] for v in per_metric.values()) else "no"
    return {"verdict": verdict, "per_metric": per_metric}


TIMING_ENSEMBLE = "timing_ensemble"  # the follow-up's 0.5 smoothness + 0.5 gripper timing, by its variant


def followup_jobs(results: pd.DataFrame) -> pd.DataFrame:
    """The follow-up protocol's trained jobs (reading=followup), the timing ensemble named apart."""
    reading, stage = _column(results, "reading", "ours"), _column(results, "stage", "full")
    jobs = results[(reading == "followup") & (stage == "full")].copy()
    protocol = _number(jobs, "regime.contamination") == PROTOCOL_RATE
    jobs = jobs[(jobs["regime"] == "early_release") & protocol]
    # the variant name of a long variant is hashed: the members are read from their own column
    members = _column(jobs, "metric.members", "").astype(str)
    timing = (jobs["metric"] == "ensemble") & members.str.contains("gripper_timing")
    jobs["condition"] = np.where(timing, TIMING_ENSEMBLE, jobs["metric"])
    jobs["testbed"] = _column(jobs, "testbed", default_choices()["testbed"]).astype(
        str
    )  # others: a variant key
    return jobs


PROTOCOL_RATE = 0.75  # the follow-up's pool: 60 early releases of 80; other rates are its sweep's cells
EARLY_RELEASE_RATE = float(OmegaConf.load(CONF / "regime" / "early_release.yaml").contamination)


def _column(frame: pd.DataFrame, name: str, default: str) -> pd.Series:
    """`frame[name]` with `default` where it is missing (an older table, or a value left at its default)."""
    values = frame[name] if name in frame else pd.Series(default, index=frame.index, dtype=object)
    return values.fillna(default)


def _number(jobs: pd.DataFrame, column: str) -> pd.Series:
    """A variant column as numbers (NaN where the job left the value at its default)."""
    values = jobs[column] if column in jobs else pd.Series(np.nan, index=jobs.index)
    return pd.to_numeric(values, errors="coerce")


def _keep_of_none(jobs: pd.DataFrame, keep: pd.Series) -> pd.Series:
    """`none` keeps every demo, so its variant names no keep fraction (study.pipeline.variant.ignored):
    it joins the cell whose other jobs (run beside it) have its contamination and train on as many."""
    cells = jobs.assign(keep=keep)[keep.notna()].groupby(["rate", "n_train_demos"])["keep"].unique()
    unique = {k: v[0] for k, v in cells.items() if len(v) == 1}
    none = (jobs["metric"] == "none") & keep.isna()
    found = [unique.get((r, n), np.nan) for r, n in zip(jobs["rate"], jobs["n_train_demos"], strict=True)]
    return keep.where(~none, pd.Series(found, index=jobs.index, dtype=float))


def sweep_table(results: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """The follow-up's contamination x keep sweep (`make followup-sweep`): per (rate, keep, condition)
    the demos trained on and the curated success (%) with its CI over seeds."""
    reading = _column(results, "reading", "ours")
    jobs = results[(reading == "followup") & (results["regime"] == "early_release")].copy()
    # a rate equal to the early-release regime's own default is no variant key: the job left it there
    jobs["rate"] = _number(jobs, "regime.contamination").fillna(EARLY_RELEASE_RATE)
    jobs["keep"] = _keep_of_none(jobs, _number(jobs, "curation.keep_fraction"))
    jobs = jobs[(jobs["rate"] != PROTOCOL_RATE) & jobs["keep"].notna()]
    rows = []
    for (rate, keep, metric), cell in jobs.groupby(["rate", "keep", "metric"]):
        success = mean_ci(100 * cell["success_rate_large"].to_numpy(dtype=float), n_boot, seed)
        rows.append(
            {"contamination": rate, "keep": keep, "condition": metric, "seeds": cell["seed"].nunique()}
            | {"trained_on": int(cell["n_train_demos"].iloc[0]), "success": success[0]}
            | {"success_ci": _interval(success, 1)}
        )
    return pd.DataFrame(rows).set_index(["contamination", "keep", "condition"]) if rows else pd.DataFrame()


def c13(jobs: pd.DataFrame, testbed: str, n_boot: int = N_BOOT) -> dict[str, object]:
    """C13 on one testbed: the detector of highest mean AUROC has curated success below every other
    detector's. Per other detector, the paired (best - other) success over seeds: below if its CI's
    upper end is < 0, above if its lower end is > 0. Holds if below every one, fails if above any."""
    mine = jobs[(jobs["testbed"] == testbed) & ~jobs["condition"].isin(["oracle", "none"])]
    if mine.empty:
        return {"verdict": "not run", "best": None, "per_detector": {}}
    best = mine.groupby("condition")["auroc"].mean().idxmax()
    wide = mine.pivot_table(index="seed", columns="condition", values="success_rate_large")
    per_detector = {}
    for other in [c for c in wide.columns if c != best]:
        mean, low, high = mean_ci((wide[best] - wide[other]).dropna().to_numpy(), n_boot)
        side = "below" if high < 0 else "above" if low > 0 else "inconclusive"
        per_detector[other] = {"difference": mean, "ci": (low, high), "best is": side}
    sides = {v["best is"] for v in per_detector.values()}
    verdict = "yes" if sides == {"below"} else "no" if "above" in sides else "inconclusive"
    return {"verdict": verdict, "best": best, "per_detector": per_detector}


def length_note(jobs: pd.DataFrame, trained: pd.DataFrame) -> str:
    """What the sweep holds of the length study and the follow-up protocol, and what to run for the rest."""
    if jobs.empty and trained.empty:
        return (
            "**No length-study jobs** in this sweep: run `make length` (detection on success-ended demos, "
            "whole and truncated) and `make followup` (the follow-up's training protocol)."
        )
    parts = [
        f"{testbed}: {cell['seed'].nunique()} seeds of detection ({', '.join(sorted(set(cell['control'])))})"
        for testbed, cell in jobs.groupby("testbed")
    ]
    parts += [
        f"{testbed}: {cell['seed'].nunique()} seeds of the follow-up protocol ({len(cell)} trained jobs)"
        for testbed, cell in trained.groupby("testbed")
    ]
    missing = [] if not trained.empty else ["`make followup` for the trained protocol (C13)"]
    missing += [] if not jobs.empty else ["`make length` for detection (C11, C12)"]
    return "; ".join(parts) + (f". Not run yet: {', '.join(missing)}." if missing else ".")


def verdict_lines(table: pd.DataFrame, jobs: pd.DataFrame, trained: pd.DataFrame) -> list[str]:
    """C11-C13 per testbed, each with the metrics and CIs that decide it."""
    lines = []
    for testbed in sorted(set(jobs["testbed"]) | set(trained["testbed"])):
        if testbed in set(jobs["testbed"]) and (testbed, "whole") in table.index.droplevel(2):
            first = c11(table, testbed)
            lines.append(
                f"**{testbed}, C11: {first['verdict']}.** Reaching AUROC >= {REACH}: "
                f"{', '.join(first['reaching']) or 'none'}; "
                f"missing it: {', '.join(first['missing']) or 'none'}; "
                f"|AUROC - 0.5| >= 0.45 (a view added after a smoke pool, not the verdict): "
                f"{', '.join(first['far_from_chance']) or 'none'}. Of the follow-up's own seven (gripper "
                f"timing for length; our ensemble for its own), reaching it: "
                f"{', '.join(first['followup_seven_reaching']) or 'none'}."
            )
            if (testbed, "truncated") in table.index.droplevel(2):
                second = c12(jobs, first["reaching"], testbed)
                losses = ", ".join(
                    f"{m} {v['loss']:+.3f} [{v['ci'][0]:+.3f}, {v['ci'][1]:+.3f}]"
                    for m, v in second["per_metric"].items()
                )
                lines.append(f"**{testbed}, C12: {second['verdict']}.** " + (losses or "C11 counted none."))
        third = c13(trained, testbed)
        if third["best"] is not None:
            sides = ", ".join(
                f"{m} {v['difference']:+.3f} [{v['ci'][0]:+.3f}, {v['ci'][1]:+.3f}]"
                for m, v in third["per_detector"].items()
            )
            lines.append(
                f"**{testbed}, C13: {third['verdict']}.** The best detector is {third['best']}; its "
                f"success minus each other detector's (paired over seeds): {sides}."
            )
    return lines


def followup_table(trained: pd.DataFrame, n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> pd.DataFrame:
    """Per (testbed, condition): AUROC and curated success (%) with CIs, the follow-up's published
    pair beside (study.report.reference.FOLLOWUP)."""

    rows = []
    for (testbed, condition), cell in trained.groupby(["testbed", "condition"]):
        auroc = mean_ci(cell["auroc"].dropna().to_numpy(dtype=float), n_boot, seed)
        success = mean_ci(100 * cell["success_rate_large"].to_numpy(dtype=float), n_boot, seed)
        published = FOLLOWUP.get(condition, (None, None))
        rows.append(
            {"testbed": testbed, "condition": condition, "seeds": cell["seed"].nunique()}
            | {"auroc": auroc[0], "auroc_ci": _interval(auroc), "success": success[0]}
            | {"success_ci": _interval(success, 1), "published_auroc": published[0]}
            | {"published_success": published[1]}
        )
    return pd.DataFrame(rows).set_index(["testbed", "condition"]) if rows else pd.DataFrame()


def _interval(values: tuple[float, float, float], digits: int = 3) -> str:
    return "—" if np.isnan(values[1]) else f"[{values[1]:.{digits}f}, {values[2]:.{digits}f}]"


def misaligned(scores: pd.DataFrame) -> tuple[float, float]:
    """(AUROC keyed by id, AUROC as the follow-up's code computes it) of one job's `scores.csv`: its
    demos saved as demo_0, demo_1, ... with the clean ones first (as that code collects them), read
    back in lexicographic key order (demo_0, demo_1, demo_10, ...) and matched to labels by position."""
    clean = (scores["defect"] == CLEAN).to_numpy()
    keyed = roc_auc_score(clean, scores["score"])
    saved = scores.assign(clean=clean).sort_values([CLEAN, "demo_id"], ascending=[False, True])
    saved = saved.assign(key=[f"demo_{i}" for i in range(len(saved))])
    loaded = saved.sort_values("key")  # the scores in the order the keys load
    return float(keyed), float(roc_auc_score(saved[CLEAN].to_numpy(), loaded["score"].to_numpy()))


def misalignment_table(jobs: pd.DataFrame, outputs: Path) -> pd.DataFrame:
    """Per (testbed, metric) of the whole-demo length jobs: mean AUROC keyed by id and misaligned
    (each job's `scores.csv`, its `path` taken from `outputs`)."""
    rows = []
    for (testbed, metric), cell in jobs[jobs["control"] == "whole"].groupby(["testbed", "metric"]):
        pairs = [misaligned(pd.read_csv(Path(outputs) / path / SCORES)) for path in cell["path"]]
        keyed, shifted = np.mean(pairs, axis=0)
        rows.append({"testbed": testbed, "metric": metric, "seeds": len(pairs), "by_id": keyed})
        rows[-1] |= {"by_position": shifted, "difference": shifted - keyed}
    return pd.DataFrame(rows).set_index(["testbed", "metric"]) if rows else pd.DataFrame()


@one_line_errors("study.report.length")
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--outputs", default="outputs")
    args = parser.parse_args(argv)
    jobs = length_jobs(pd.read_parquet(f"{args.outputs}/results.parquet"))
    if jobs.empty:
        raise SystemExit(
            f"no length-study jobs in {args.outputs}/results.parquet: run `make length OUT={args.outputs}`"
        )
    table = auroc_table(jobs)
    print(table.round(3).to_string())
    for testbed in sorted(jobs["testbed"].unique()):
        first = c11(table, testbed)
        print(
            f"{testbed}: C11 {first['verdict']}: reaching {first['reaching']}, missing {first['missing']}, "
            f"|AUROC - 0.5| >= 0.45: {first['far_from_chance']}"
        )
        second = c12(jobs, first["reaching"], testbed)
        print(f"{testbed}: C12 {second['verdict']}: {second['per_metric']}")
    trained = followup_jobs(pd.read_parquet(f"{args.outputs}/results.parquet"))
    for testbed in sorted(trained["testbed"].unique()):
        third = c13(trained, testbed)
        print(f"{testbed}: C13 {third['verdict']}: the best detector {third['best']}:", third["per_detector"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
