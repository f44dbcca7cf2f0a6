"""The instrument check: its tables on known numbers, and the command on a tiny scale."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.evaluate import FAILURE_MODES
from study.report import validation
from study.validate import __main__ as cli
from study.validate.grid import CHECK_CONDITIONS, cells, regime_of
from study.validate.summary import instrument_table, meets_bar


def _jobs(successes: dict[str, list[float]], n_eval: int = 500) -> pd.DataFrame:
    rows = []
    for condition, values in successes.items():
        for seed, s in enumerate(values):
            row = {"sim": "rigid", "policy": "mlp", "condition": condition, "seed": seed}
            row |= {"success_rate_large": s, "success_rate": s, "n_eval_large": n_eval, "total_seconds": 1.0}
            row |= {f"failure_{m}": (1 - s) * (m == "never_grasped") for m in FAILURE_MODES}
            rows.append(row)
    return pd.DataFrame(rows)


def test_the_summary_computes_seed_sd_binomial_sd_and_the_paired_effect() -> None:
    table = instrument_table(_jobs({"clean": [0.6, 0.7, 0.8], "early_release": [0.5, 0.5, 0.9]}))
    clean = table.set_index("condition").loc["clean"]
    assert clean["success"] == pytest.approx(70.0)
    assert clean["sd_seeds"] == pytest.approx(10.0)  # sample sd of 60, 70, 80
    assert clean["sd_binomial"] == pytest.approx(100 * np.sqrt(0.7 * 0.3 / 500))
    assert clean["never_grasped"] == pytest.approx(30.0)
    released = table.set_index("condition").loc["early_release"]
    assert released["effect"] == pytest.approx(np.mean([-10.0, -20.0, 10.0]))
    assert released["effect_se"] == pytest.approx(np.std([-10.0, -20.0, 10.0], ddof=1) / np.sqrt(3))
    assert np.isnan(clean["effect"])
    assert list(meets_bar(table).fillna("n/a")) == [False, "n/a"]  # sd 10 > 6
    steady = instrument_table(_jobs({"clean": [0.6, 0.62, 0.64]}))
    assert bool(meets_bar(steady).iloc[0])


def test_a_condition_is_clean_or_one_injector_on_40_percent() -> None:
    assert regime_of("clean").contamination == 0.0
    detour = regime_of("detour")
    assert (detour.injectors, detour.contamination) == (["detour"], 0.4)
    assert len(cells(["rigid"], ["mlp"], list(CHECK_CONDITIONS), range(2), "smoke")) == 12
    with pytest.raises(ValueError, match="unknown policy option.*known: .*mlp"):
        cells(["rigid"], ["nope"], ["clean"], range(2), "smoke")


def test_the_command_runs_a_tiny_check_and_reuses_finished_jobs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["--outputs", str(tmp_path), "--scale", "smoke", "--seeds", "2", "--n-eval", "8"]
    args += ["--sims", "rigid", "--policies", "mlp", "--conditions", "clean", "early_release"]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert "[1/4] sim=rigid policy=mlp clean seed=0" in out and "[4/4]" in out
    folder = tmp_path / "validate"
    table = pd.read_csv(folder / "instrument.csv")
    assert list(table["condition"]) == ["clean", "early_release"]
    assert set(table["n_seeds"]) == {2} and set(table["n_eval"]) == {8}
    assert {"sd_seeds", "sd_binomial", "effect", *FAILURE_MODES} <= set(table.columns)
    assert len(pd.read_parquet(folder / "jobs.parquet")) == 4
    assert pd.read_csv(folder / "expert.csv")["expert_success"].min() >= 0.99
    assert cli.main(args) == 0  # again: every job is read back, none retrained
    assert capsys.readouterr().out.count("(done before)") == 4
    sentences = validation.validation_sentences(validation.load_validation(tmp_path), "rigid", "mlp")
    clean = table.set_index("condition").loc["clean"]
    assert any(f"clean success is {clean['success']:.1f}% over 2 seeds" in line for line in sentences)
    assert any(line.startswith("40% `early_release` changes success by") for line in sentences)
    (folder / "instrument.csv").unlink()
    assert cli.main(["--outputs", str(tmp_path), "--scale", "smoke", "--collect"]) == 0  # runs nothing
    rebuilt = pd.read_csv(folder / "instrument.csv")
    pd.testing.assert_frame_equal(rebuilt.drop(columns="job_seconds"), table.drop(columns="job_seconds"))


def test_the_command_rejects_an_unknown_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["--outputs", str(tmp_path), "--sims", "soft", "--scale", "smoke"]) == 2
    assert "unknown sim option(s) soft" in capsys.readouterr().err
    assert not (tmp_path / "validate").exists()
    note = validation.validation_note(validation.load_validation(tmp_path))
    assert note.startswith("**No instrument check found**") and "make validate" in note


def test_one_seed_and_an_empty_collect_are_refused(tmp_path: Path, capsys) -> None:
    """One seed has no between-seed sd; --collect on a folder with no jobs has nothing to tabulate."""
    assert cli.main(["--outputs", str(tmp_path), "--scale", "smoke", "--seeds", "1"]) == 2
    assert "--seeds must be >= 2" in capsys.readouterr().err
    assert cli.main(["--outputs", str(tmp_path), "--scale", "smoke", "--collect"]) == 2
    assert "found no finished instrument job" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing written
