"""The length study's verdicts (C11, C12) from a results table whose AUROCs are constructed."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from study.metrics import PAPER_DETECTORS
from study.report import length

WHOLE = "stage=detect,testbed.episode_end=success"
CUT = WHOLE + ",detection.length_control=truncate,detection.truncate_t=auto"


def _results(whole: dict[str, float], cut: dict[str, float], seeds: int = 10) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    rows = []
    for variant, values in ((WHOLE, whole), (CUT, cut)):
        for metric, auroc in values.items():
            for seed in range(seeds):
                noisy = float(np.clip(auroc + rng.normal(0, 0.005), 0, 1))
                rows.append(
                    {"variant": variant, "stage": "detect", "metric": metric, "seed": seed, "auroc": noisy}
                    | {"auroc_length_matched": None, "length_spearman": 0.5, "truncate_t": 50.0}
                    | {"honest_ceiling": 0.9}
                )
    rows.append({"variant": "", "stage": "full", "metric": "knn", "seed": 0, "auroc": 0.9})  # not the study's
    return pd.DataFrame(rows)


def test_five_metrics_reaching_the_bar_hold_c11_and_each_must_lose_under_truncation() -> None:
    whole = dict.fromkeys(PAPER_DETECTORS, 0.99) | {"knn": 0.6, "alignment": 0.7}
    cut = dict.fromkeys(PAPER_DETECTORS, 0.6) | {"entropy": 0.95}  # entropy keeps its AUROC
    jobs = length.length_jobs(_results(whole, cut))
    assert set(jobs["control"]) == {"whole", "truncated"} and set(jobs["testbed"]) == {"numpy"}
    table = length.auroc_table(jobs)
    first = length.c11(table, "numpy")
    assert first["verdict"] == "yes" and set(first["reaching"]) == set(PAPER_DETECTORS) - {"knn", "alignment"}
    second = length.c12(jobs, first["reaching"], "numpy")
    assert second["verdict"] == "no" and not second["per_metric"]["entropy"]["loses"]
    assert second["per_metric"]["length"]["loses"]


def test_three_metrics_missing_fail_c11_and_a_far_but_inverted_metric_is_only_the_added_view() -> None:
    whole = dict.fromkeys(PAPER_DETECTORS, 0.7) | {"length": 0.0, "entropy": 0.99}
    table = length.auroc_table(length.length_jobs(_results(whole, whole)))
    first = length.c11(table, "numpy")
    assert first["verdict"] == "no" and first["reaching"] == ["entropy"]
    assert first["followup_seven_reaching"] == ["entropy"]  # gripper timing did not run here
    assert set(first["far_from_chance"]) == {"length", "entropy"}
    assert length.c12(length.length_jobs(_results(whole, whole)), [], "numpy")["verdict"] == "not applicable"


def _trained(success: dict[str, float], auroc: dict[str, float], seeds: int = 10) -> pd.DataFrame:
    rng = np.random.default_rng(1)
    rows = []
    for metric, rate in success.items():
        timing = metric == length.TIMING_ENSEMBLE
        for seed in range(seeds):
            rows.append(
                {"reading": "followup", "stage": "full", "regime": "early_release", "seed": seed}
                | {"regime.contamination": "0.75", "curation.keep_fraction": "0.75", "n_train_demos": 60}
                | {"metric": "ensemble" if timing else metric, "auroc": auroc[metric]}
                | {"variant": "reading=followup,...~5faa02243e" if timing else ""}  # hashed, as long ones are
                | {"metric.members": "[smoothness,gripper_timing]" if timing else None}
                | {"success_rate_large": float(np.clip(rate + rng.normal(0, 0.01), 0, 1))}
            )
    return pd.DataFrame(rows)


def test_c13_holds_when_the_best_detector_trains_the_worst_policy() -> None:
    auroc = {"gripper_timing": 0.97, "knn": 0.8, length.TIMING_ENSEMBLE: 0.9, "oracle": 1.0}
    decoupled = {"gripper_timing": 0.1, "knn": 0.6, length.TIMING_ENSEMBLE: 0.9, "oracle": 0.95}
    jobs = length.followup_jobs(_trained(decoupled, auroc))
    assert set(jobs["condition"]) == {"gripper_timing", "knn", length.TIMING_ENSEMBLE, "oracle"}
    verdict = length.c13(jobs, "numpy")
    assert verdict["best"] == "gripper_timing" and verdict["verdict"] == "yes"  # the oracle is no detector
    coupled = decoupled | {"gripper_timing": 0.95}
    assert length.c13(length.followup_jobs(_trained(coupled, auroc)), "numpy")["verdict"] == "no"
    assert length.c13(jobs.iloc[:0], "numpy")["verdict"] == "not run"


def test_the_followup_table_sets_each_published_pair_beside_its_own_condition() -> None:
    auroc = {"gripper_timing": 0.97, "ensemble": 0.3, length.TIMING_ENSEMBLE: 0.9}
    table = length.followup_table(length.followup_jobs(_trained(dict.fromkeys(auroc, 0.5), auroc)))
    assert table.loc[("numpy", length.TIMING_ENSEMBLE), "published_auroc"] == 0.761  # its own ensemble
    assert table.loc[("numpy", "gripper_timing"), "published_success"] == 13.3
    assert pd.isna(table.loc[("numpy", "ensemble"), "published_auroc"])  # ours is another ensemble


def test_the_followups_label_order_on_a_pool_of_twelve() -> None:
    """4 clean demos saved first as demo_0..demo_3, 8 defective as demo_4..demo_11, loaded as demo_0,
    demo_1, demo_10, demo_11, demo_2, ...: a perfect score reads as AUROC 0.625 by hand."""
    ids = [f"demo-{i:04d}" for i in range(12)]
    scores = pd.DataFrame({"demo_id": ids, "defect": ["clean"] * 4 + ["early_release"] * 8})
    scores["score"] = (scores["defect"] == "clean").astype(float)
    assert length.misaligned(scores) == (1.0, 0.625)
    shuffled = scores.sample(frac=1.0, random_state=0)  # the rows' order in scores.csv does not matter
    assert length.misaligned(shuffled) == (1.0, 0.625)


def test_the_misalignment_table_reads_each_jobs_scores(tmp_path) -> None:
    scores = pd.DataFrame({"demo_id": [f"demo-{i:04d}" for i in range(12)]})
    scores["defect"] = ["clean"] * 4 + ["early_release"] * 8
    scores["score"] = (scores["defect"] == "clean").astype(float)
    for seed in range(2):
        (tmp_path / f"job{seed}").mkdir()
        scores.to_csv(tmp_path / f"job{seed}" / "scores.csv", index=False)
    jobs = pd.DataFrame({"testbed": "numpy", "control": "whole", "metric": "knn", "path": ["job0", "job1"]})
    table = length.misalignment_table(jobs, tmp_path)
    assert table.loc[("numpy", "knn"), "by_id"] == 1.0 and table.loc[("numpy", "knn"), "by_position"] == 0.625


def test_an_empty_sweep_gives_empty_tables_and_a_note_naming_the_commands() -> None:
    empty = pd.DataFrame({"regime": [], "metric": [], "variant": [], "seed": [], "auroc": []})
    jobs, trained = length.length_jobs(empty), length.followup_jobs(empty)
    assert jobs.empty and trained.empty and length.followup_table(trained).empty
    note = length.length_note(jobs, trained)
    assert "make length" in note and "make followup" in note


def test_the_readme_block_has_a_verdict_per_claim_and_testbed(tmp_path) -> None:
    from study.report import headline

    whole = dict.fromkeys(PAPER_DETECTORS, 0.99) | {"knn": 0.6, "alignment": 0.7}
    detect = _results(whole, dict.fromkeys(PAPER_DETECTORS, 0.6))
    auroc = {"gripper_timing": 0.97, "knn": 0.8}
    trained = _trained({"gripper_timing": 0.1, "knn": 0.6}, auroc).assign(variant="reading=followup")
    results = pd.concat([detect, trained], ignore_index=True).assign(scale="paper")
    results.to_parquet(tmp_path / "results.parquet")
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- length-claims:start -->\nold\n<!-- length-claims:end -->\nrest\n")
    block = headline.update_length(tmp_path, readme)
    text = readme.read_text()
    assert "old" not in text and text.startswith("intro") and text.rstrip().endswith("rest")
    rows = {line.split(":")[0].strip("| "): line for line in block.splitlines() if line.startswith("| C1")}
    assert "| yes (10 seeds) |" in rows["C11"] and "| yes (10 seeds) |" in rows["C12"]
    assert "| yes (10 seeds) |" in rows["C13"]
    with pytest.raises(headline.HeadlineError, match="make length"):
        headline.update_length(tmp_path / "empty", readme)


def test_the_sweep_table_keeps_the_protocols_cell_apart_and_states_what_each_trained_on() -> None:
    protocol = _trained({"knn": 0.2, "oracle": 0.3}, {"knn": 1.0, "oracle": 1.0})
    cell = protocol.assign(**{"regime.contamination": "0.2", "curation.keep_fraction": "0.25"})
    cell = cell.assign(n_train_demos=np.where(cell["metric"] == "oracle", 20, 20), seed=cell["seed"] + 10)
    default = cell.assign(**{"regime.contamination": None, "curation.keep_fraction": "0.5"})  # 0.4: no key
    table = length.sweep_table(pd.concat([protocol, cell, default], ignore_index=True))
    assert list(table.index) == [  # the protocol's cell is C13's, not the sweep's
        (0.2, 0.25, "knn"),
        (0.2, 0.25, "oracle"),
        (0.4, 0.5, "knn"),
        (0.4, 0.5, "oracle"),
    ]
    assert set(table["trained_on"]) == {20} and set(table["seeds"]) == {10}
    none = cell[cell["metric"] == "knn"].assign(metric="none", **{"curation.keep_fraction": None})
    beside = length.sweep_table(pd.concat([protocol, cell, none], ignore_index=True))
    assert (0.2, 0.25, "none") in beside.index, "none's variant has no keep: it joins the cell run beside it"
    assert len(length.followup_jobs(pd.concat([protocol, cell], ignore_index=True))) == len(protocol)
