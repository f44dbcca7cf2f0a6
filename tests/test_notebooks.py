"""End to end: a real smoke sweep through the CLI, then every notebook executed on it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import nbformat
import pandas as pd
import pytest

from study.pipeline.aggregate import aggregate
from study.pipeline.config import PROJECT_ROOT
from study.report import book as paper

pytestmark = pytest.mark.slow
NOTEBOOKS = PROJECT_ROOT / "notebooks"
SOURCES = sorted(p.stem for p in NOTEBOOKS.glob("[0-9][0-9]_*.py"))
FIGURES = ["fig1_auroc", "fig2_structural_success", "fig3_auroc_vs_success", "testbed_demos", "roc_curves"]
FIGURES += ["instrument"]


def _env() -> dict[str, str]:
    env = dict(os.environ, RERUN_ANALYTICS="0", PYTHONHASHSEED="0")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(PROJECT_ROOT), env.get("PYTHONPATH", "")) if p)
    return env


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One real smoke sweep of the paper grid (about a minute on two cores), shared by this module."""
    out = tmp_path_factory.mktemp("sweep")
    cmd = [
        sys.executable,
        "-m",
        "study.pipeline.run",
        "-m",
        "+experiment=paper",
        "scale=smoke",
        "rerun=off",
        f"paths.outputs={out}",
        "hydra.launcher.n_jobs=2",
    ]
    run = subprocess.run(cmd, cwd=PROJECT_ROOT, env=_env(), capture_output=True, text=True, timeout=600)
    if run.returncode != 0:  # some job failed: the notebooks must still report on the rest
        warnings.warn(f"smoke sweep exited {run.returncode}: {run.stderr[-400:]}", stacklevel=1)
    aggregate(out)  # the sweep's own callback does not run if hydra aborted early
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) > 0, run.stderr[-2000:]
    return out


def _outputs_text(nb: nbformat.NotebookNode) -> str:
    chunks = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            chunks.append(out.get("text", ""))
            chunks.extend(str(v) for v in out.get("data", {}).values())
    return "\n".join(chunks)


def test_every_notebook_executes_and_exports(sweep: Path) -> None:
    run = subprocess.run(
        [sys.executable, "-m", "study.report.book", "--outputs", str(sweep)],
        cwd=PROJECT_ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert run.returncode == 0, run.stdout + run.stderr[-3000:]
    assert len(SOURCES) == 7
    for stem in SOURCES:
        assert f"{stem}: ok" in run.stdout
        nb = nbformat.read(sweep / "paper" / f"{stem}.ipynb", as_version=4)
        assert not [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
        assert (sweep / "paper" / f"{stem}.html").stat().st_size > 10_000
    index = (sweep / "paper" / "index.html").read_text()
    assert all(f'href="{stem}.html"' in index for stem in SOURCES)
    for name in FIGURES:
        for ext in ("png", "pdf"):
            assert (sweep / "figures" / f"{name}.{ext}").stat().st_size > 0, name
    # a sweep without an instrument check: page 6 says so instead of failing
    assert "No instrument check found" in _outputs_text(
        nbformat.read(sweep / "paper" / "06_instrument.ipynb", as_version=4)
    )
    claims = nbformat.read(sweep / "paper" / "05_claims.ipynb", as_version=4)
    text = _outputs_text(claims)
    assert all(f"C{i}" in text for i in range(1, 11))


def test_claims_table_of_the_sweep_has_ten_rows(sweep: Path) -> None:
    from study import report

    claims = report.check_claims(report.load_results(sweep), n_boot=200)
    assert len(claims) == 10
    assert set(claims["holds"]) <= {"yes", "no", "inconclusive"}


def test_a_notebook_reports_missing_jobs_instead_of_failing(sweep: Path, tmp_path: Path) -> None:
    partial = tmp_path / "partial"
    shutil.copytree(sweep, partial, ignore=shutil.ignore_patterns("paper", "figures", "policy.pt"))
    gone = ["structural/knn/seed=0", "subtle/oracle/seed=42", "structural/none/seed=7"]
    for job in gone:
        shutil.rmtree(partial / "runs" / "smoke" / job, ignore_errors=True)
    shutil.rmtree(partial / "runs" / "smoke" / "structural" / "alignment", ignore_errors=True)  # a metric
    aggregate(partial)
    failed = paper.run_notebooks(partial, NOTEBOOKS, only=["01", "03", "05"])
    assert failed == []
    text = _outputs_text(nbformat.read(partial / "paper" / "05_claims.ipynb", as_version=4))
    assert "job(s) missing" in text
    for job in gone:
        assert job in text
    assert "structural/alignment/seed=42" in text


def test_a_failing_notebook_is_named_and_exits_non_zero(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "nbs"
    folder.mkdir()
    (folder / "00_ok.py").write_text("# %%\nprint('fine')\n")
    (folder / "01_broken.py").write_text("# %%\nraise RuntimeError('on purpose')\n")
    outputs = tmp_path / "out"
    outputs.mkdir()
    assert paper.main(["--outputs", str(outputs), "--notebooks", str(folder)]) == 1
    captured = capsys.readouterr()
    assert "00_ok: ok" in captured.out and "01_broken: FAILED" in captured.out
    assert "01_broken" in captured.err
    assert (outputs / "paper" / "01_broken.html").exists()  # the partial run is still saved
