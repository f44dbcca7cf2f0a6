"""report.html beside an audit: built from its notebook template, offline, every figure drawn.

The suite runs audits with report=off ($DEMO_AUDIT_REPORT, set in tests/conftest.py); these tests
ask for report=on. The page is checked in headless Chromium as the book is (study.report.browser).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from study import audit
from study.audit.app import main as audit_main
from study.audit.page import FIGURE_CLASS, REPORT
from study.pipeline.layout import AUDIT_RESULT
from study.report import browser
from tests.conftest import run_main
from tests.test_api import files as files  # noqa: F401  (the fixture: small LeRobot and robomimic files)
from tests.test_formats import corrupted
from tests.test_formats import small as small  # noqa: F401  (the fixture the corrupted copies start from)
from tests.test_jigsaws import root as root  # noqa: F401  (the fixture: a small JIGSAWS root)

FIGURES_JS = f"""Array.from(document.querySelectorAll('figure.{FIGURE_CLASS} img')).map(i =>
  ({{ok: i.complete && i.naturalWidth > 0, inline: i.src.startsWith('data:image/png')}}))"""


def _audit(capsys, outputs: Path, *args: str) -> Path:
    done = run_main(audit_main, *args, f"paths.outputs={outputs}", "rerun=off", capture=capsys)
    assert done.returncode == 0, done.stderr[-3000:]
    (result,) = outputs.rglob(AUDIT_RESULT)
    return result.parent


def _check_page(page: Path, shot: Path) -> list[dict]:
    """Open `page` offline in headless Chromium: no error, no request off the machine; returns its
    figures and leaves a screenshot that is not blank."""
    try:
        browser.find_chromium()
    except browser.BrowserMissing as exc:
        pytest.fail(f"{exc} (then rerun the tests)")
    with browser.chromium() as chrome:
        report = chrome.open(page.resolve().as_uri())
        assert report.errors == [] and report.remote == [] and report.broken_images == []
        figures = chrome.evaluate(FIGURES_JS)
        chrome.screenshot(shot)
    pixels = np.asarray(Image.open(shot).convert("L"))
    assert pixels.std() > 5, "the screenshot is blank"
    return figures


def test_metric_all_report_has_a_section_per_metric_and_opens_offline(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = _audit(
        capsys,
        tmp_path / "out",
        "dataset.format=robomimic",
        f"dataset.path={files['robomimic']}",
        "metric=all",
        "dataset.labels.source=csv",
        f"dataset.labels.csv={files['labels']}",
        "dataset.labels.positive=[clean]",
        "report=on",
    )
    page = folder / REPORT
    text = page.read_text()
    metrics = __import__("json").loads((folder / AUDIT_RESULT).read_text())["metrics"]
    for metric in metrics:
        assert f"<h2>{metric}</h2>" in text
    assert (
        "AUROC" in text
        and "Spearman r with length" in text
        and "hdf5_filter_key&quot;: &quot;audit_knn" in text
    )
    assert "<script" not in text and "http" not in text.replace("http-equiv", "")  # nothing to fetch
    figures = _check_page(page, tmp_path / "report.png")
    assert len(figures) == 3 * len(metrics) + 1  # ranked, by label, paths per metric; the heatmap
    assert all(f["ok"] and f["inline"] for f in figures)


def test_api_report_of_a_lerobot_frame_shows_the_command(files: dict[str, Path], tmp_path: Path) -> None:
    frame = audit.score(files["lerobot"], metrics=["knn"])
    page = audit.write_report(frame, tmp_path / "api")
    text = page.read_text()
    assert "lerobot-edit-dataset" in text and "<h2>knn</h2>" in text and "rank correlation" not in text
    figures = _check_page(page, tmp_path / "api.png")
    assert len(figures) == 2 and all(f["ok"] for f in figures)  # no labels: ranked and paths


def test_report_off_by_default_in_tests_and_a_bad_dataset_writes_none(
    files: dict[str, Path],
    small: dict[str, Path],  # noqa: F811
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    folder = _audit(capsys, tmp_path / "a", f"dataset.path={files['lerobot']}", "metric=length")
    assert not (folder / REPORT).exists()  # DEMO_AUDIT_REPORT=off (tests/conftest.py)
    path, _, (file, _, problem, _) = corrupted("lerobot", "missing column", small, tmp_path)
    args = [f"dataset.path={path}", "metric=knn", f"paths.outputs={tmp_path / 'b'}", "report=on"]
    done = run_main(audit_main, *args, capture=capsys)
    assert done.returncode == 1 and problem in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "b").exists()


def test_a_jigsaws_report_reads_the_task_the_audit_read(
    root,  # noqa: ANN001, F811
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The page rereads the dataset with the audit's own reader options (config.yaml): a JIGSAWS root
    holds several tasks, and only dataset.jigsaws_task says which one was audited."""
    path, _ = root
    args = ["dataset.format=jigsaws", f"dataset.path={path}", "dataset.jigsaws_task=Suturing"]
    folder = _audit(capsys, tmp_path, *args, "dataset.labels.source=jigsaws", "metric=length", "report=on")
    text = (folder / REPORT).read_text()
    assert "no curation tool" in text and "AUROC" in text and "<h2>length</h2>" in text
