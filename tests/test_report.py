"""Unit tests of the executable paper's helpers on small synthetic results tables (no sweep needed)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study import report
from study.pipeline import layout
from study.report import headline
from study.report import reference as ref

SEEDS = (42, 0, 7)
OFFSETS = {42: -1.0, 0: 0.0, 7: 1.0}  # a symmetric per-seed wobble, so seed means equal the centre


def synthetic(auroc_wobble: float = 0.005, success_wobble: float = 0.5, scale: str = "paper") -> pd.DataFrame:
    """A full results table centred on the paper's numbers (60% subtle success where the paper has none)."""
    rows = []
    for regime in report.REGIMES:
        for k, metric in enumerate(report.PAPER_CONDITIONS):
            sign = 1.0 if k % 2 else -1.0  # metrics wobble in opposite directions: differences vary by seed
            a = ref.reference("auroc", regime, metric)
            s = ref.reference("success", regime, metric)
            for seed in SEEDS:
                auroc = 1.0 if metric == "oracle" else (a.mean if a else np.nan)
                rows.append(
                    {
                        "regime": regime,
                        "metric": metric,
                        "seed": seed,
                        "scale": scale,
                        "status": "ok",
                        "auroc": np.nan if metric == "none" else auroc + sign * auroc_wobble * OFFSETS[seed],
                        "success_rate": ((s.mean if s else 60.0) + sign * success_wobble * OFFSETS[seed])
                        / 100,
                        "path": f"runs/{regime}/{metric}/seed={seed}",
                    }
                )
    return pd.DataFrame(rows)


def as_loaded(table: pd.DataFrame, tmp_path: Path) -> pd.DataFrame:
    """Round-trip through results.parquet and `load_results`, as a notebook would read it."""
    table.to_parquet(tmp_path / "results.parquet", index=False)
    return report.load_results(tmp_path)


def set_auroc(table: pd.DataFrame, regime: str, metric: str, value: float) -> pd.DataFrame:
    out = table.copy()
    out.loc[(out["regime"] == regime) & (out["metric"] == metric), "auroc"] = value
    return out


@pytest.fixture
def results(tmp_path: Path) -> pd.DataFrame:
    return as_loaded(synthetic(), tmp_path)


def verdicts(table: pd.DataFrame) -> dict[str, str]:
    claims = report.check_claims(table, n_boot=500)
    return dict(zip(claims["claim"], claims["holds"], strict=True))


# ---------------------------------------------------------------- tables


def test_summary_is_mean_and_population_sd(results: pd.DataFrame) -> None:
    stats = report.summary(results, "success").set_index(["regime", "metric"])
    row = stats.loc[("structural", "knn")]
    values = 48.0 + 0.5 * np.array([1.0, 0.0, -1.0])
    assert row["mean"] == pytest.approx(values.mean())
    assert row["sd"] == pytest.approx(values.std(ddof=0))
    assert row["n"] == 3


def test_fmt_mean_sd_and_dash_for_missing() -> None:
    assert report.fmt_mean_sd(0.96812, 0.0041) == "0.968 ± 0.004"
    assert report.fmt_mean_sd(55.33, 0.94, 1) == "55.3 ± 0.9"
    assert report.fmt_mean_sd(np.nan, 0.1) == "—"
    assert report.fmt_mean_sd(None, None) == "—"


def test_comparison_table_puts_paper_beside_ours_and_leaves_missing_rows_empty(results: pd.DataFrame) -> None:
    table = report.comparison_table(results, "success", "subtle", digits=1).set_index("key")
    assert table.loc["iforest", "paper"] == "71.3 ± 10.9"
    assert table.loc["iforest", "ours"].startswith("71.3 ±")
    assert table.loc["knn", "paper"] == "—"  # the paper's Table III has no kNN row
    assert list(table.index[:2]) == ["oracle", "iforest"]  # the paper's row order
    auroc = report.comparison_table(results, "auroc", "structural").set_index("key")
    assert "oracle" not in auroc.index and "none" not in auroc.index


def test_reference_tables_have_no_invented_rows() -> None:
    assert ref.SUCCESS["subtle"]["knn"] is None and ref.SUCCESS["subtle"]["alignment"] is None
    assert ref.reference("auroc", "subtle", "oracle") is None
    assert ref.reference("auroc", "structural", "knn") == ref.Ref(0.863, 0.025)


def test_load_results_on_an_empty_folder_gives_an_empty_table(tmp_path: Path) -> None:
    table = report.load_results(tmp_path)
    assert table.empty and {"regime", "metric", "seed", "auroc", "success"} <= set(table.columns)
    assert report.missing_jobs(table).empty
    assert "No finished jobs" in report.missing_note(table, tmp_path)
    claims = report.check_claims(table, n_boot=50)
    assert len(claims) == 10 and set(claims["holds"]) == {"inconclusive"}


# ---------------------------------------------------------------- missing jobs


def test_missing_jobs_lists_the_holes_of_the_grid(tmp_path: Path) -> None:
    full = synthetic()
    holes = (full["regime"] == "structural") & (full["metric"] == "knn") & (full["seed"] == 0)
    holes |= (full["regime"] == "subtle") & (full["metric"] == "oracle")
    table = as_loaded(full[~holes], tmp_path)  # before runs/ exists: its rows name no job folder there
    failed = layout.job_dir(tmp_path, "paper", "structural", "knn", 0)
    failed.mkdir(parents=True)
    (failed / layout.FAILURE).write_text(json.dumps({"regime": "structural", "metric": "knn", "seed": 0}))
    missing = report.missing_jobs(table, tmp_path)
    assert len(missing) == 4
    assert set(zip(missing["regime"], missing["metric"], missing["seed"], strict=True)) == {
        ("structural", "knn", 0),
        ("subtle", "oracle", 42),
        ("subtle", "oracle", 0),
        ("subtle", "oracle", 7),
    }
    assert missing.set_index(["metric", "seed"]).loc[("knn", 0), "status"] == "failed"
    note = report.missing_note(table, tmp_path)
    assert "4 job(s) missing" in note and "structural/knn/seed=0 (failed)" in note
    assert len(report.expected_grid(table)) == 2 * 9 * 3


def test_a_claim_needing_a_missing_metric_is_inconclusive(tmp_path: Path) -> None:
    full = synthetic()
    table = as_loaded(full[~((full["regime"] == "subtle") & (full["metric"] == "oracle"))], tmp_path)
    v = verdicts(table)
    assert v["C5"] == "inconclusive" and v["C6"] == "inconclusive"  # both need the subtle oracle
    assert v["C1"] == "yes"  # detection claims do not


# ---------------------------------------------------------------- bootstrap and gap


def test_claim_table_is_deterministic(results: pd.DataFrame) -> None:
    a, b = report.check_claims(results, n_boot=300), report.check_claims(results, n_boot=300)
    pd.testing.assert_frame_equal(a, b)


def test_gap_recovered_formula() -> None:
    cols = {("success", "structural", k): i for i, k in enumerate(["none", "oracle", "knn", "alignment"])}
    m = report.Means(np.array([[36.0, 62.0, 49.0, 36.0], [40.0, 40.0, 45.0, 40.0]]), cols)
    rec = report.gap_recovered(m, "structural", "knn")
    assert rec[0] == pytest.approx((49 - 36) / (62 - 36))
    assert np.isnan(rec[1])  # no gap to recover: undefined, not infinite
    assert report.gap_recovered(m, "structural", "alignment")[0] == pytest.approx(0.0)
    paper = report.gap_table(synthetic()).set_index(["regime", "metric"])
    assert paper.loc[("structural", "knn"), "paper"] == pytest.approx((48.0 - 36.0) / (62.7 - 36.0))
    assert paper.loc[("structural", "knn"), "recovered"] == pytest.approx((48.0 - 36.0) / (62.7 - 36.0))


# ---------------------------------------------------------------- claims


def test_claims_hold_on_data_shaped_like_the_paper(results: pd.DataFrame) -> None:
    claims = report.check_claims(results, n_boot=500)
    assert list(claims["claim"]) == [f"C{i}" for i in range(1, 11)]
    assert set(claims["holds"]) == {"yes"}, claims[["claim", "holds", "ours", "ci_low"]]
    assert (claims["paper"] > 0).all()  # each claim holds in the paper's own tables
    parts = report.check_claim_parts(results, n_boot=200)
    assert parts["paper_holds"].all() and (parts["holds"] == "yes").all()


def test_swapping_iforest_and_knn_flips_c1(results: pd.DataFrame) -> None:
    swapped = set_auroc(set_auroc(results, "subtle", "iforest", 0.871), "subtle", "knn", 0.968)
    v = verdicts(swapped)
    assert v["C1"] == "no"
    assert v["C2"] == "yes"  # the structural claims are untouched


@pytest.mark.parametrize(
    ("claim", "regime", "metric", "value"),
    [
        ("C2", "structural", "iforest", 0.80),  # iforest no longer near chance
        ("C3", "structural", "entropy", 0.70),
        ("C4", "subtle", "ensemble", 0.90),
        ("C9", "structural", "alignment", 0.40),  # AUROCs no longer comparable
        ("C10", "subtle", "length", 0.70),
    ],
)
def test_detection_claims_flip_when_the_data_flips(
    results: pd.DataFrame, claim: str, regime: str, metric: str, value: float
) -> None:
    assert verdicts(results)[claim] == "yes"
    assert verdicts(set_auroc(results, regime, metric, value))[claim] == "no"


def test_downstream_claims_flip_when_success_flips(results: pd.DataFrame) -> None:
    table = results.copy()
    pick = (table["regime"] == "structural") & (table["metric"] == "smoothness")
    table.loc[pick, "success"] = 50.0  # an action-only metric now beats no curation by 14 points
    v = verdicts(table)
    assert v["C7"] == "no" and v["C8"] == "no"
    flat = results.copy()
    flat.loc[flat["regime"] == "structural", "success"] = 40.0  # no structural gap at all
    assert verdicts(flat)["C6"] == "no"


def test_wide_seed_spread_makes_a_claim_inconclusive(tmp_path: Path) -> None:
    table = as_loaded(synthetic(success_wobble=20.0), tmp_path)  # seed sd of ~16 points
    assert verdicts(table)["C7"] == "inconclusive"


def test_one_seed_is_always_inconclusive(results: pd.DataFrame) -> None:
    one = results[results["seed"] == 42]
    assert set(report.check_claims(one, n_boot=50)["holds"]) == {"inconclusive"}


def set_success(
    table: pd.DataFrame, regime: str, metric: str, value: float, wobble: float = 1.0
) -> pd.DataFrame:
    """Success of one condition centred on `value`, with a per-seed spread of `wobble` points."""
    out = table.copy()
    pick = (out["regime"] == regime) & (out["metric"] == metric)
    out.loc[pick, "success"] = value + wobble * out.loc[pick, "seed"].map(OFFSETS).astype(float)
    return out


def test_c5_fails_on_its_gap_even_when_the_share_cannot_be_evaluated(results: pd.DataFrame) -> None:
    """The 3-seed case of the issue: no oracle-vs-none gap (CI wholly below the 5-point bar) and
    an undefined recovered share. One condition clearly fails, so the claim is "no", and the
    sentence names that condition and its CI instead of calling the claim inconclusive."""
    table = set_success(results, "subtle", "oracle", 58.0, wobble=1.0)
    table = set_success(table, "subtle", "none", 60.0, wobble=-1.0)  # a -2 point gap: no share
    parts = report.check_claim_parts(table, n_boot=500).query("claim == 'C5'")
    assert list(parts["holds"]) == ["no", "inconclusive"]
    assert np.isnan(parts["ours"].iloc[1])
    claims = report.check_claims(table, n_boot=500)
    row = claims[claims["claim"] == "C5"].iloc[0]
    assert row["holds"] == "no"
    assert row["decided_by"] == parts["condition"].iloc[0]
    sentence = report.claim_sentence(row)
    assert "does not reproduce" in sentence and "clearly fails" in sentence
    assert "inconclusive" not in sentence and "straddles" not in sentence
    assert parts["condition"].iloc[0] in sentence  # the deciding condition, by name
    ci_text = sentence.split("95% CI [")[1].split("]")[0]
    lo, hi = (float(x) for x in ci_text.split(", "))
    assert lo <= hi < 0  # the CI quoted is the failing condition's, and it lies below 0


def test_conjunction_margin_is_a_three_valued_and() -> None:
    margins = np.array(
        [
            [0.2, -0.1, np.nan, 0.3, np.nan],
            [0.5, np.nan, 0.4, 0.1, np.nan],
        ]
    )
    got = report.conjunction_margin(margins)
    assert got[0] == 0.2 and got[1] == -0.1 and got[3] == 0.1  # smallest; a failure wins over NaN
    assert np.isnan(got[2]) and np.isnan(got[4])  # holds so far, but one condition is unknown


def test_c5_on_the_paper_seeds_is_no_when_every_resample_fails_one_way_or_the_other(
    results: pd.DataFrame,
) -> None:
    """The 3-seed paper run: oracle below none on average (gap -17 points), so the share is
    undefined on the seed means and in every resample without a positive gap; the resamples
    with a gap have a share far below 0.5. Every resample fails a condition: the verdict is "no"."""
    table = results.copy()
    per_seed = {"oracle": (60.0, 20.0, 72.0), "none": (74.0, 68.0, 62.0), "iforest": (70.0, 16.0, 48.0)}
    for metric, values in per_seed.items():
        for seed, value in zip((0, 7, 42), values, strict=True):
            pick = (table["regime"] == "subtle") & (table["metric"] == metric) & (table["seed"] == seed)
            table.loc[pick, "success"] = value
    claims = report.check_claims(table, n_boot=2000)
    row = claims[claims["claim"] == "C5"].iloc[0]
    assert row["holds"] == "no" and row["ci_high"] <= 0 and np.isfinite(row["ours"])
    sentence = report.claim_sentence(row)
    assert "does not reproduce" in sentence and "cannot be evaluated" not in sentence
    assert "oracle − none success gap" in sentence  # the weakest condition on the seed means


@pytest.mark.parametrize(
    "change",
    [
        lambda t: t,
        lambda t: set_auroc(t, "subtle", "iforest", 0.5),
        lambda t: set_auroc(t, "structural", "knn", 0.62),
        lambda t: set_success(set_success(t, "subtle", "oracle", 58.0), "subtle", "none", 60.0),
        lambda t: set_success(t, "structural", "knn", 40.0),
        lambda t: t[~((t["regime"] == "structural") & (t["metric"] == "alignment"))],
        lambda t: t[t["seed"] == 42],
    ],
    ids=["paper-like", "iforest-chance", "knn-borderline", "no-subtle-gap", "knn-none", "gone", "one-seed"],
)
def test_every_verdict_agrees_with_its_sentence(results: pd.DataFrame, change) -> None:  # noqa: ANN001
    table = change(results)
    claims = report.check_claims(table, n_boot=300)
    parts = report.check_claim_parts(table, n_boot=300)
    seen = set()
    for _, row in claims.iterrows():
        cid, sentence = row["claim"], report.claim_sentence(row)
        seen.add(row["holds"])
        verb = {"yes": " reproduces:", "no": " does not reproduce:", "inconclusive": " is inconclusive:"}
        assert verb[row["holds"]] in sentence, (cid, sentence)
        assert [v for k, v in verb.items() if k != row["holds"] and v in sentence] == [], sentence
        own = parts[parts["claim"] == cid]["holds"]
        if "no" in set(own):  # a conjunction that clearly fails one condition is "no"
            assert row["holds"] == "no", (cid, sentence)
        if row["holds"] == "yes":
            assert row["ci_low"] > 0 and set(own) == {"yes"}, (cid, sentence)
        if row["holds"] == "no":
            assert "at or below 0" in sentence and "straddles" not in sentence, sentence
    assert seen  # at least one verdict was checked


def test_verdict_note_anchors_each_claim_and_links_its_evidence(results: pd.DataFrame) -> None:
    note = report.verdict_note(results, ["C1", "C5"])
    assert note.startswith("(claim-c1)=\n**C1**") and "\n\n(claim-c5)=\n**C5**" in note
    assert "{numref}`fig-auroc`" in note and "{numref}`tab-gap-subtle`" in note
    assert "(claim-" not in report.verdict_note(results, ["C1"], anchor=False)
    assert all(c.evidence for c in report.claims())  # every claim points at what shows it


# ---------------------------------------------------------------- the policy-aware family beside the paper's


def with_policy_aware(table: pd.DataFrame, auroc: float = 0.99, success: float = 0.62) -> pd.DataFrame:
    """The synthetic table plus bc_loss and demo_score rows on every regime and seed."""
    extra = []
    for metric in ("bc_loss", "demo_score"):
        rows = table[table["metric"] == "knn"].copy()
        extra.append(rows.assign(metric=metric, auroc=auroc, success_rate=success))
    return pd.concat([table, *extra], ignore_index=True)


def test_a_paper_only_sweep_reports_exactly_the_papers_rows(results: pd.DataFrame) -> None:
    assert report.reported_detectors(results) == report.PAPER_DETECTORS
    table = report.comparison_table(results, "auroc", "subtle")
    assert sorted(table["key"]) == sorted(report.PAPER_DETECTORS)
    assert set(table["family"]) == {"action-only", "state-aware"}


def test_policy_aware_metrics_are_reported_beside_the_paper_as_a_third_family(tmp_path: Path) -> None:
    table = as_loaded(with_policy_aware(synthetic()), tmp_path)
    assert report.reported_detectors(table) == (*report.PAPER_DETECTORS, "bc_loss", "demo_score")
    auroc = report.comparison_table(table, "auroc", "structural").set_index("key")
    assert auroc.loc["demo_score", "family"] == "policy-aware" and auroc.loc["demo_score", "paper"] == "—"
    assert auroc.loc["demo_score", "ours"].startswith("0.990")
    assert "family" in report.shown(report.comparison_table(table, "success", "subtle")).columns
    gaps = report.gap_table(table).set_index(["regime", "metric"])
    assert gaps.loc[("structural", "bc_loss"), "family"] == "policy-aware"
    assert len(report.expected_grid(table)) == 2 * 11 * 3 and report.missing_jobs(table, tmp_path).empty


def test_the_papers_claims_ignore_a_better_policy_aware_metric(tmp_path: Path) -> None:
    # bc_loss at AUROC 0.99 beats iforest on subtle; C1 is about the paper's seven and still holds.
    (tmp_path / "plain").mkdir()
    table = as_loaded(with_policy_aware(synthetic()), tmp_path)
    assert (
        report.comparison_table(table, "auroc", "subtle").set_index("key").loc["bc_loss", "ours_mean"] > 0.97
    )
    assert verdicts(table) == verdicts(as_loaded(synthetic(), tmp_path / "plain"))


def test_the_target_is_met_only_by_a_metric_good_in_both_regimes_and_both_judges(tmp_path: Path) -> None:
    def target(auroc: float, success: float, folder: str) -> pd.DataFrame:
        (tmp_path / folder).mkdir()
        table = as_loaded(with_policy_aware(synthetic(), auroc, success), tmp_path / folder)
        return report.target_table(table, n_boot=200).set_index("key")

    # Oracle / none success: 72.0 / 55.3 on subtle, 62.7 / 36.0 on structural (the paper's).
    good = target(0.99, 0.70, "good")  # recovers (70 - 55.3) / 16.7 = 0.88 and (70 - 36) / 26.7 > 1
    assert good.loc["bc_loss", "recovered subtle"] == pytest.approx((70 - 55.3) / (72 - 55.3))
    assert good.loc["bc_loss", "meets"] and good.loc["bc_loss", "verdict"] == "yes"
    assert not good.loc[list(report.PAPER_DETECTORS), "meets"].any()  # the paper: no metric does
    assert "2 of 9 metrics meet the target" in report.target_note(good.reset_index())
    assert not target(0.94, 0.70, "detects_less")["meets"].any()  # AUROC below 0.95
    weak = target(0.99, 0.62, "recovers_less")  # subtle: (62 - 55.3) / 16.7 = 0.40 < 2/3
    assert not weak["meets"].any()
    assert "No metric meets the target" in report.target_note(weak.reset_index())


def test_the_target_note_says_when_a_regime_has_no_gap_to_recover(tmp_path: Path) -> None:
    table = synthetic()
    flat = (table["regime"] == "subtle") & (table["metric"] == "oracle")
    table.loc[flat, "success_rate"] = 0.50  # below no curation's 55.3%: no subtle gap
    table = as_loaded(with_policy_aware(table, 0.99, 0.70), tmp_path)
    target = report.target_table(table, n_boot=50)
    assert not target["meets"].any() and target["recovered subtle"].isna().all()
    note = report.target_note(target, report.oracle_gaps(table))
    assert "No metric meets the target" in note and "On subtle the oracle does not beat no curation" in note


# ---------------------------------------------------------------- headline


MAP = "<!-- claims-map:start -->\nold map\n<!-- claims-map:end -->\n"
README = "# demo\n\nintro\n\n<!-- headline:start -->\nold table\n<!-- headline:end -->\n\n" + MAP + "\nrest\n"


def test_headline_rewrites_only_the_block(tmp_path: Path) -> None:
    synthetic().to_parquet(tmp_path / "results.parquet", index=False)
    readme = tmp_path / "README.md"
    readme.write_text(README)
    assert headline.main(["--outputs", str(tmp_path), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert text.startswith("# demo\n\nintro\n\n<!-- headline:start -->\n")
    assert text.endswith("<!-- claims-map:end -->\n\nrest\n")
    assert "old table" not in text and "old map" not in text
    assert "| claim | default |" in text and "| C1: " in text and "(3 seeds)" in text  # the claims map
    row = "| kNN | 0.871 ± 0.004 | 0.871 ± 0.003 | 0.863 ± 0.004 | 0.863 ± 0.025 | 48.0 ± 0.4 | 48.0 ± 4.3 |"
    assert row in text
    assert "3 seed(s)" in text and "scale `paper`" in text
    assert headline.main(["--outputs", str(tmp_path), "--readme", str(readme)]) == 0
    assert readme.read_text() == text  # idempotent


def test_headline_refuses_smoke_and_missing_markers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    synthetic(scale="smoke").to_parquet(tmp_path / "results.parquet", index=False)
    readme = tmp_path / "README.md"
    readme.write_text(README)
    assert headline.main(["--outputs", str(tmp_path), "--readme", str(readme)]) == 2
    assert "smoke" in capsys.readouterr().err and readme.read_text() == README
    assert headline.main(["--outputs", str(tmp_path), "--readme", str(readme), "--allow-smoke"]) == 0
    readme.write_text("# no markers\n")
    assert headline.main(["--outputs", str(tmp_path), "--readme", str(readme), "--allow-smoke"]) == 2
    assert "markers" in capsys.readouterr().err
    readme.write_text(README.replace(MAP, ""))
    assert headline.main(["--outputs", str(tmp_path), "--readme", str(readme), "--allow-smoke"]) == 2
    assert "claims-map:start" in capsys.readouterr().err and readme.read_text() == README.replace(MAP, "")
    with pytest.raises(headline.HeadlineError):
        headline.rewrite("<!-- headline:end --> <!-- headline:start -->", "x")
