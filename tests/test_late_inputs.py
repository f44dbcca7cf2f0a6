"""Inputs that failed late or with someone else's words: each is refused first, naming the key and the fix."""

from __future__ import annotations

from pathlib import Path

import pytest

from study.pipeline.run import main as run
from study.report import book, scorecard
from tests.conftest import run_main

SMOKE = ("scale=smoke", "rerun=off")


@pytest.mark.parametrize(
    ("metric", "option", "kind"),
    [
        ("smoothness", "metric.ee_columns=[50,51,52]", "state"),
        ("length", "+metric.action_columns=[99]", "action"),
    ],
)
def test_a_column_beyond_the_testbed_is_refused_before_any_pool(
    metric: str, option: str, kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """It failed after the pool was built, leaving a job folder."""
    done = run_main(run, f"metric={metric}", option, *SMOKE, f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode == 1
    assert f"that the numpy testbed's {kind} lacks" in done.stderr and "choose among 0.." in done.stderr
    assert not (tmp_path / "runs").exists() and not (tmp_path / "cache").exists()


def test_an_export_seed_out_of_range_names_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """numpy's "expected non-negative integer" named no key."""
    from study.export import main as export

    done = run_main(export, "seed=-1", "scale=smoke", f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode == 1 and "seed=-1 is out of range: allowed integers 0..4294967295" in done.stderr
    assert not (tmp_path / "export").exists()


def test_the_scorecard_names_an_unknown_scale(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """It said the metric had no job."""
    with pytest.raises(SystemExit) as done:
        scorecard.main(["--metric", "knn", "--outputs", str(tmp_path), "--scale", "foo"])
    assert done.value.code == 2
    assert "--scale foo is not a scale: allowed paper | smoke" in capsys.readouterr().err


def test_the_book_names_an_only_that_matches_no_page(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """It raised "no notebooks NN_*.py" (a traceback) though the notebooks were there."""
    with pytest.raises(SystemExit) as done:
        book.main(["--outputs", str(tmp_path), "--only", "99_nope"])
    assert done.value.code == 2
    err = capsys.readouterr().err
    assert "--only 99_nope names no notebook" in err and "01_detection" in err


def test_a_broken_up_instrument_is_named_in_the_folder() -> None:
    """`+instrument=paper_literal sim=rigid` ran the learner alone, in a folder that said nothing of it."""
    from tests.test_layout import job_folder

    whole = job_folder("paths.outputs=/o", "+instrument=paper_literal")
    broken = job_folder("paths.outputs=/o", "+instrument=paper_literal", "sim=rigid")
    assert whole == "runs/paper/subtle/knn/sim=compliant,policy=mlp/seed=42"
    assert broken == "runs/paper/subtle/knn/instrument=paper_literal,policy=mlp/seed=42"


def test_a_metric_value_of_the_wrong_type_is_not_blamed_on_an_import(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    done = run_main(
        run, "metric=bc_loss", "metric.training.lr=abc", *SMOKE, f"paths.outputs={tmp_path}", capture=capsys
    )
    assert done.returncode == 1 and "a parameter has a value of the wrong type" in done.stderr
    assert "must be importable" not in done.stderr


def test_an_explicit_key_the_metric_lacks_is_not_written_into_it(compose) -> None:
    """A command line's `metric.n_neighbours=...` (another metric's key) left entropy unbuildable."""
    from study.metrics import DETECTORS
    from study.pipeline.reading import metric_config

    cfg = compose("metric=entropy", "reading=author_code")
    merged = metric_config(cfg.metric, cfg.reading, DETECTORS, ["n_neighbours"])
    assert "n_neighbours" not in merged and merged.sign == -1  # the reading's own options still apply
