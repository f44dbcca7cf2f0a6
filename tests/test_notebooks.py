"""End to end: a real smoke sweep through the CLI, every notebook executed on it, the book built
from them, and the book read in headless Chromium (the system package)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
import warnings
from pathlib import Path

import nbformat
import pandas as pd
import pytest

from study.pipeline import layout
from study.pipeline import run as pipeline_run
from study.pipeline.aggregate import aggregate
from study.pipeline.config import PROJECT_ROOT
from study.report import book as paper
from study.report import browser
from study.report.landing import BOX_CLASS
from tests.conftest import Ran, run_captured

pytestmark = pytest.mark.slow
NOTEBOOKS = PROJECT_ROOT / "notebooks"
SOURCES = sorted(p.stem for p in NOTEBOOKS.glob("[0-9][0-9]_*.py"))
FIGURES = ["fig1_auroc", "fig2_structural_success", "fig3_auroc_vs_success", "testbed_demos", "roc_curves"]
FIGURES += ["instrument", "dose_response", "severity_auroc"]
BOOK_BUDGET_S = 60.0  # the bound: the book builds from the smoke sweep in under a minute


def _env() -> dict[str, str]:
    env = dict(os.environ, RERUN_ANALYTICS="0", PYTHONHASHSEED="0")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(PROJECT_ROOT), env.get("PYTHONPATH", "")) if p)
    return env


# The robustness experiments on a few of their cells (the full ones are hundreds of paper-scale
# jobs): the paper-literal instrument's grid on two seeds, two injectors' dose curves at two rates
# with their clean anchor and the oracle's curve, three severity levels, both policy classes at the
# paper's rate with their anchor. Each leaves most of its
# grid missing on purpose, so the pages must say what is missing and report the rest.
ROBUSTNESS_SUBSETS = (
    ("robustness", "+instrument=paper_literal", "seed=0,7"),
    ("dose", "regime=tremor,early_release", "regime.contamination=0.2,0.6", "seed=0,1"),
    ("dose", "regime=clean", "regime.contamination=0", "metric=none,oracle", "seed=0,1"),
    ("dose", "regime=any_defect", "metric=oracle", "regime.contamination=0.2,0.6", "seed=0,1"),
    ("severity", "+severity=early_release_0,early_release_4,tremor_0", "seed=0,1"),
    ("readings", "reading=author_code", "seed=0"),
    ("policy_class", "regime=early_release", "regime.contamination=0.4", "seed=0,1"),
    ("policy_class", "regime=clean", "regime.contamination=0", "seed=0,1"),  # BC's: the dose anchor's jobs
)
POLICY_CLASS_ANCHOR = ROBUSTNESS_SUBSETS[-1]
# The readings page reads the fit's tables: a smoke fit on one fit seed, judged on one held-out seed.
SMOKE_FIT = ("--scale", "smoke", "--fit-seeds", "1000", "--heldout-seeds", "0", "--name", "smoke_fit")


def run_experiment(out: Path, experiment: str, *overrides: str) -> Ran:
    """`python -m study.pipeline.run -m +experiment=...` at smoke scale into `out`, run in this process:
    ten fresh processes would spend about 7 s each importing torch and Hydra and setting up torch's
    optimiser, more than their smoke jobs take. One worker: the suite's other worker has the other
    core, and at smoke scale a worker's start-up costs more than its share of the jobs."""
    args = ["-m", f"+experiment={experiment}", *overrides]
    args += ["scale=smoke", "rerun=off", f"paths.outputs={out}", "hydra.launcher.n_jobs=1"]
    return run_captured(pipeline_run.main, *args)


def smoke_fit(out: Path) -> None:
    """`python -m study.fit` at smoke scale, in this process and over a smaller space (two pool
    options, the isolation forest as ours), as tests/test_readings.py runs it: the readings page needs
    the fit's tables, not the whole search (about 90 CPU s in a fresh process, a third of that here)."""
    from study.fit import search, tables
    from study.fit.__main__ import main
    from study.fit.space import METRIC_OPTIONS, POOL_OPTIONS

    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(METRIC_OPTIONS, "iforest", METRIC_OPTIONS["iforest"][:1])
        patch.setattr(tables, "POOL_OPTIONS", POOL_OPTIONS[:2])
        patch.setattr(search, "POOL_OPTIONS", POOL_OPTIONS[:2])
        assert main([*SMOKE_FIT, "--outputs", str(out), "--conf-dir", str(out / "conf")]) == 0


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One real smoke sweep of the paper grid, then of the policy-aware metrics and of a few cells of
    each robustness experiment into the same outputs (a few minutes on two cores), shared by this module."""
    out = tmp_path_factory.mktemp("sweep")
    for experiment, *overrides in (("paper",), ("policy_aware",), *ROBUSTNESS_SUBSETS):
        run = run_experiment(out, experiment, *overrides)
        if run.returncode != 0:  # some job failed: the notebooks must still report on the rest
            warnings.warn(f"smoke sweep exited {run.returncode}: {run.stderr[-400:]}", stacklevel=1)
    smoke_fit(out)
    aggregate(out)  # the sweep's own callback does not run if hydra aborted early
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) > 0, run.stderr[-2000:]
    return out


@pytest.fixture(scope="module")
def book(sweep: Path) -> tuple[Path, subprocess.CompletedProcess, float]:
    """`python -m study.report.book` on the sweep, as `make notebooks` runs it: (html dir, run, s)."""
    started = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "study.report.book", "--outputs", str(sweep)],
        cwd=PROJECT_ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert run.returncode == 0, run.stdout + run.stderr[-3000:]
    return layout.book_html_dir(sweep), run, time.perf_counter() - started


def _outputs_text(nb: nbformat.NotebookNode) -> str:
    chunks = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            chunks.append(out.get("text", ""))
            chunks.extend(str(v) for v in out.get("data", {}).values())
    return "\n".join(chunks)


def test_every_notebook_executes_into_one_book(sweep: Path, book) -> None:  # noqa: ANN001
    html, run, seconds = book
    assert len(SOURCES) == 14
    # a sweep without the length study: page 12 says what to run instead of failing
    length = _outputs_text(nbformat.read(layout.book_source_dir(sweep) / "12_length.ipynb", as_version=4))
    assert "No length-study jobs" in length and "make length" in length
    # a sweep without JIGSAWS audits: page 13 says what it needs and where the data come from
    real_page = layout.book_source_dir(sweep) / "13_real_operators.ipynb"
    real = _outputs_text(nbformat.read(real_page, as_version=4))
    assert "No JIGSAWS audits" in real and "make jigsaws" in real and "CodeRahman/JIGSAWS-DATA" in real
    # a sweep without an instrument check: page 6 says so instead of failing
    assert "No instrument check found" in _outputs_text(
        nbformat.read(layout.book_source_dir(sweep) / "06_instrument.ipynb", as_version=4)
    )
    assert run.stdout.strip().splitlines()[-1] == str(html / "index.html")  # make paper ends with it
    assert "0 warning(s)" in run.stdout, run.stderr[-3000:]  # every label the prose points at exists
    built = float(re.search(r"book built in ([\d.]+) s", run.stdout).group(1))
    # the Sphinx build itself; executing the notebooks adds ~30 s on an idle 2-core machine, more
    # on a shared one, so the whole run is printed rather than held to the bound
    assert built < BOOK_BUDGET_S, f"the book took {built:.0f} s to build ({seconds:.0f} s with the notebooks)"
    print(f"notebooks + book: {seconds:.1f} s, of which the book {built:.1f} s")
    for stem in SOURCES:
        assert f"{stem}: ok" in run.stdout
        nb = nbformat.read(layout.book_source_dir(sweep) / f"{stem}.ipynb", as_version=4)
        assert not [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
        assert (html / f"{stem}.html").stat().st_size > 10_000
    index = (html / "index.html").read_text()
    assert all(f'href="{stem}.html"' in index for stem in SOURCES)  # one chapter per notebook, in order
    assert [index.index(f'href="{stem}.html"') for stem in SOURCES] == sorted(
        index.index(f'href="{stem}.html"') for stem in SOURCES
    )
    for name in FIGURES:
        for ext in ("png", "pdf"):
            assert (sweep / "figures" / f"{name}.{ext}").stat().st_size > 0, name
    claims = nbformat.read(layout.book_source_dir(sweep) / "05_claims.ipynb", as_version=4)
    text = _outputs_text(claims)
    assert all(f"C{i}" in text for i in range(1, 11))
    detection = _outputs_text(
        nbformat.read(layout.book_source_dir(sweep) / "01_detection.ipynb", as_version=4)
    )
    assert "policy-aware" in detection and "Demo-SCORE" in detection  # the third family, beside the paper's
    recovery = _outputs_text(
        nbformat.read(layout.book_source_dir(sweep) / "04_detection_vs_recovery.ipynb", as_version=4)
    )
    assert "meet the target" in recovery or "meets the target" in recovery
    readings = _outputs_text(nbformat.read(layout.book_source_dir(sweep) / "09_readings.ipynb", as_version=4))
    assert "Entries within ±0.05 of the paper" in readings and "smoke_fit" in readings
    assert "author_code" in readings  # its (one-seed) grid is a column of the claims under each reading


def _anchors(page: Path) -> set[str]:
    return set(re.findall(r'id="([^"]+)"', page.read_text()))


def test_the_claims_map_links_every_claim_to_its_page_and_figures(sweep: Path, book) -> None:  # noqa: ANN001
    html, _, _ = book
    from study import report

    index = (html / "index.html").read_text()
    table = index[index.index('id="tab-claims-map"') :].split("</table>")[0]
    verdicts = report.check_claims(report.paper_grid(report.load_results(sweep)))
    rows = table.split("<tr")[2:]  # after the header row
    assert len(rows) == len(verdicts) == 10
    for row, (_, claim) in zip(rows, verdicts.iterrows(), strict=True):
        assert f"<strong>{claim['claim']}</strong>" in row and f"<strong>{claim['holds']}</strong>" in row
        links = re.findall(r'href="([^"#]+)#([^"]+)"', row)
        assert len(links) == 1 + len(claim["evidence"]), row  # the page, then each figure or table
        assert links[0][1] == f"claim-{claim['claim'].lower()}"
        for page, anchor in links:
            assert anchor in _anchors(html / page), (claim["claim"], page, anchor)
        assert re.search(r"(Figure|Table) \d+\.\d+", row)  # numbered, as the prose cites them


FOLDED_JS = """(() => {
  const box = document.querySelector('details.hide.above-input');
  const code = box.querySelector('.cell_input, pre');
  box.scrollIntoView({block: 'center'});
  const r = box.querySelector('summary').getBoundingClientRect();
  return {open: box.open, visible: code.checkVisibility(), text: code.innerText.length,
          x: r.left + r.width / 2, y: r.top + r.height / 2};
})()"""


def test_the_book_reads_in_headless_chromium(sweep: Path, book) -> None:  # noqa: ANN001
    """Every page renders without console errors or remote requests, every figure's image loads,
    and a folded code cell opens on a real click."""
    html, _, _ = book
    try:
        browser.find_chromium()
    except browser.BrowserMissing as exc:
        pytest.fail(f"{exc} (then rerun the tests)")
    pages = ["index", *SOURCES]
    with browser.chromium() as chrome:
        for name in pages:
            page = chrome.open((html / f"{name}.html").as_uri())
            assert page.errors == [], (name, page.errors)
            assert page.remote == [], (name, page.remote)  # offline: nothing but local files
            assert page.broken_images == [], (name, page.broken_images)
            assert chrome.evaluate(f"document.querySelectorAll('.{BOX_CLASS}').length") == 1, name
            if name == "index":
                continue
            source = (layout.book_source_dir(sweep) / f"{name}.ipynb").read_text()
            expected = source.count("{glue:figure}")
            shown = [i for i in page.images if i["inFigure"]]
            assert len(shown) == expected, (name, shown)
            numbered = chrome.evaluate("document.querySelectorAll('figure .caption-number').length")
            assert numbered == expected, name
            assert chrome.evaluate("document.querySelectorAll('details.hide.above-input').length") > 0
        chrome.open((html / "01_detection.html").as_uri())
        before = chrome.evaluate(FOLDED_JS)
        assert before["open"] is False and before["visible"] is False  # folded by default
        chrome.click(before["x"], before["y"])
        after = chrome.evaluate(FOLDED_JS)
        assert after["open"] is True and after["visible"] is True and after["text"] > 0  # one click away
        chrome.screenshot(sweep / "book.png")
    assert (sweep / "book.png").stat().st_size > 10_000


def test_claims_table_of_the_sweep_has_ten_rows(sweep: Path) -> None:
    from study import report

    claims = report.check_claims(report.load_results(sweep), n_boot=200)
    assert len(claims) == 10
    assert set(claims["holds"]) <= {"yes", "no", "inconclusive"}


def test_a_notebook_reports_missing_jobs_instead_of_failing(sweep: Path, tmp_path: Path) -> None:
    partial = tmp_path / "partial"
    # no fit either (`make paper` alone makes none): the readings page says so and cites no missing table
    shutil.copytree(sweep, partial, ignore=shutil.ignore_patterns("paper", "figures", "policy.pt", "fit"))
    gone = ["structural/knn/seed=0", "subtle/oracle/seed=42", "structural/none/seed=7"]
    for job in gone:
        shutil.rmtree(partial / "runs" / "smoke" / job, ignore_errors=True)
    shutil.rmtree(partial / "runs" / "smoke" / "structural" / "alignment", ignore_errors=True)  # a metric
    aggregate(partial)
    chapters = paper.run_notebooks(partial, NOTEBOOKS, only=["01", "03", "05", "09"])
    assert [c.stem for c in chapters if c.error] == []
    text = _outputs_text(nbformat.read(layout.book_source_dir(partial) / "05_claims.ipynb", as_version=4))
    assert "job(s) missing" in text
    for job in gone:
        assert job in text
    assert "structural/alignment/seed=42" in text
    built = paper.build_book(partial, chapters)  # a partial sweep still gives a book
    readings = layout.book_source_dir(partial) / "09_readings.ipynb"
    assert "No fit in" in _outputs_text(nbformat.read(readings, as_version=4))  # and names `make fit`
    assert [w for w in built.warnings if readings.name in w] == []  # it cites no table it did not draw
    from study import report

    results = report.paper_grid(report.load_results(partial))
    grid = len(report.expected_grid(results))
    assert len(results) == grid - 6  # three jobs and a whole metric's three seeds are gone
    assert f"{len(results)} finished of {grid} in the grid" in built.index.read_text()  # says what is missing


def test_a_failing_notebook_is_named_and_exits_non_zero(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(paper, "prepare_sweep", lambda outputs: (None, []))  # no sweep: only the pages run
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
    page = layout.book_html_dir(outputs) / "01_broken.html"
    assert "on purpose" in page.read_text()  # the book shows the error where it happened
    assert captured.out.strip().splitlines()[-1] == str(layout.book_index(outputs))


SIDE_BY_SIDE = """# %%
import os, time
started = time.time()
time.sleep(3)
print(os.getpid(), started, time.time())
"""


def test_two_jobs_execute_two_notebooks_side_by_side_and_keep_their_order(tmp_path: Path) -> None:
    folder = tmp_path / "nbs"
    folder.mkdir()
    for stem in ("00_first", "01_second"):
        (folder / f"{stem}.py").write_text(SIDE_BY_SIDE)
    outputs = tmp_path / "out"
    outputs.mkdir()
    chapters = paper.run_notebooks(outputs, folder, jobs=2)
    assert [c.stem for c in chapters] == ["00_first", "01_second"] and not any(c.error for c in chapters)
    runs = []
    for chapter in chapters:
        nb = nbformat.read(layout.book_source_dir(outputs) / f"{chapter.stem}.ipynb", as_version=4)
        pid, started, ended = _outputs_text(nb).split()
        runs.append((int(pid), float(started), float(ended)))
    (pid_a, start_a, end_a), (pid_b, start_b, end_b) = runs
    assert pid_a != pid_b  # a kernel each
    assert start_b < end_a and start_a < end_b  # their runs overlap: one did not wait for the other


def test_an_interrupted_book_starts_no_further_notebook(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C as a chapter is written: the notebook running then may finish; the queued never start."""
    folder, ran = tmp_path / "nbs", tmp_path / "ran"
    folder.mkdir()
    ran.mkdir()
    stems = ["00_a", "01_b", "02_c", "03_d"]
    for stem in stems:
        (folder / f"{stem}.py").write_text(f"# %%\nopen({str(ran / stem)!r}, 'w').close()\n")
    outputs = tmp_path / "out"
    outputs.mkdir()

    def interrupted(*_: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(paper, "provenance_box", interrupted)  # as the first chapter is written
    with pytest.raises(KeyboardInterrupt):
        paper.run_notebooks(outputs, folder, jobs=1)
    started = sorted(p.name for p in ran.iterdir())
    assert started[0] == "00_a" and len(started) <= 2, started  # the first, at most the one running then


def test_a_book_asked_for_no_jobs_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        paper.main(["--outputs", str(tmp_path), "--jobs", "0"])
    assert exit_.value.code == 2 and "--jobs 0 is out of range" in capsys.readouterr().err
    assert not layout.book_source_dir(tmp_path).exists()  # nothing executed, nothing written


def test_the_robustness_experiments_run_at_smoke_scale_in_their_own_folders_and_resume(sweep: Path) -> None:
    from study import report
    from study.report import dose as dose_study
    from study.report import policy_class
    from study.report import severity as severity_study

    table = report.load_results(sweep, variant=None)
    assert table["path"].is_unique  # no two jobs of the experiments share a folder
    dose = dose_study.dose_results(table)
    ours = dose[dose["regime"] != "subtle"]  # subtle at 0.4 under none: the paper grid's own jobs
    # none: 2 injectors x 2 rates x 2 seeds; the oracle; the anchor; the policy-class subset's BC jobs
    # at early release's own 40%, which are the dose grid's too
    assert len(ours) == 2 * 2 * 2 + 2 * 2 + 2 * 2 + 2
    assert set(dose_study.contamination_of(ours).round(2)) == {0.0, 0.2, 0.4, 0.6}
    literal = table[table["variant"] == "sim=compliant,policy=mlp"]
    assert len(literal) == 2 * 9 * 2 and set(literal["policy"]) == {"mlp"}
    severity = severity_study.severity_results(table)
    assert len(severity) == 3 * 7 * 2 and severity["success_rate"].isna().all()  # detect only: no policy
    assert severity["variant"].str.contains("defects.release_x").any()

    # the policy-class anchor: its behaviour-cloning jobs are the dose anchor's, its diffusion ones its own
    classes = policy_class.class_jobs(table)
    anchor = [sweep / p / layout.RESULT for p in classes.loc[classes["regime"] == "clean", "path"]]
    assert len(anchor) == 2 * 2 and set(classes["policy_class"]) == {"chunk", "diffusion"}
    stamps = [p.stat().st_mtime_ns for p in anchor]
    again = run_experiment(sweep, *POLICY_CLASS_ANCHOR)
    assert again.returncode == 0, again.stderr[-2000:]
    assert (again.stdout + again.stderr).count("already finished with this config, skipped") == len(anchor)
    assert [p.stat().st_mtime_ns for p in anchor] == stamps


def test_the_robustness_pages_report_what_is_there_and_what_is_missing(sweep: Path, book) -> None:  # noqa: ANN001
    def page(stem: str) -> str:
        return _outputs_text(nbformat.read(layout.book_source_dir(sweep) / f"{stem}.ipynb", as_version=4))

    dose = page("07_dose")
    assert "job(s) of `conf/experiment/dose.yaml` missing" in dose and "**tremor**" in dose
    assert "This is also the structural regime's curve" in dose
    severity = page("08_severity")
    assert "of 1750 severity jobs finished" in severity and "**early_release**" in severity
    assert "**No Fetch jobs** in this sweep: run `make fetch`" in page("10_fetch")
    classes = page("11_policy_class")
    assert "job(s) of `conf/experiment/policy_class.yaml` missing" in classes
    assert "**behaviour cloning** at 40% early release" in classes
    assert "**flow matching (diffusion)** at 40% early release" in classes
    claims = page("05_claims")
    assert "paper_literal" in claims and "(2 seeds)" in claims and "(3 seeds)" in claims
