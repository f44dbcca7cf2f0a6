"""Execute the executable paper's notebooks on one sweep and build them into one book.

    python -m study.report.book --outputs DIR [--notebooks notebooks] [--only 01_detection] [--jobs 2]

Each `notebooks/NN_*.py` (jupytext py:percent, the source of truth) is turned into a
notebook, executed by a kernel running *this* interpreter (a throwaway kernelspec in a
temporary folder, so nothing is registered globally and no other Python is picked up),
with $DEMO_AUDIT_OUTPUTS pointing at DIR, `--jobs` kernels at a time (each notebook reads
the sweep alone, so their order of execution changes nothing). The executed notebooks land in
DIR/paper/source/;
`study.report.site` builds them, after a landing page computed from the sweep, into the
book DIR/paper/html/ (Sphinx + myst-nb + sphinx-book-theme, offline), in file-name order.
The last line printed is the path of the book's index.html. Exits 1 naming every notebook
that failed, and where (the book is still built, showing the error where it happened). A cell
that writes to stderr or prints warning text fails its notebook too: the book shows results,
and a warning on a page is a cause left unfixed (a deprecated call, a legend for an empty plot).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import shutil
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import jupytext
import nbformat
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

from study.cli import one_line_errors
from study.pipeline import layout
from study.pipeline.config import PROJECT_ROOT, project_path
from study.report.landing import Chapter, chapter_facts, landing_page, provenance_box, sweep_facts
from study.report.results import OUTPUTS_ENV, load_results, paper_grid, prepare_sweep
from study.report.site import BookBuild, build_html, prepare, title_of

KERNEL_NAME = "demo-audit-python"
CELL_TIMEOUT = 600


def notebook_sources(folder: Path, only: list[str] | None = None) -> list[Path]:
    """The numbered notebook sources in run order, optionally only those whose stem starts with a prefix."""
    paths = sorted(p for p in folder.glob("[0-9][0-9]_*.py"))
    missed = [o for o in only or [] if not any(p.stem.startswith(o) for p in paths)]
    if missed:
        raise ValueError(
            f"--only {' '.join(missed)} names no notebook of {folder}: choose among "
            f"{', '.join(p.stem for p in paths)} (a prefix such as 01 will do)"
        )
    return [p for p in paths if not only or any(p.stem.startswith(o) for o in only)]


def write_kernelspec(folder: Path, outputs: Path) -> Path:
    """A kernelspec for sys.executable in `folder` (not a Jupyter data dir), with the outputs in its env."""
    spec_dir = folder / KERNEL_NAME
    spec_dir.mkdir(parents=True, exist_ok=True)
    pythonpath = os.pathsep.join(p for p in (str(PROJECT_ROOT), os.environ.get("PYTHONPATH", "")) if p)
    spec = {
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "demo-audit (this interpreter)",
        "language": "python",
        "env": {OUTPUTS_ENV: str(outputs), "PYTHONPATH": pythonpath},
    }
    (spec_dir / "kernel.json").write_text(json.dumps(spec, indent=1))
    return folder


def _output_text(out: nbformat.NotebookNode) -> str:
    if out.get("output_type") == "stream":
        text = out.get("text", "")
    else:
        text = out.get("data", {}).get("text/plain", "")
    return "".join(text) if isinstance(text, list) else str(text)


def noise(nb: nbformat.NotebookNode) -> str | None:
    """Where an executed notebook first wrote to stderr or printed warning text, as "cell N
    (its first line) ...: the text's first line", or None when every output is quiet."""
    for index, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            text = _output_text(out)
            stderr = out.get("output_type") == "stream" and out.get("name") == "stderr"
            if not stderr and "Warning" not in text:
                continue
            first = next((line.strip() for line in text.splitlines() if line.strip()), "(blank)")
            code = next((line.strip() for line in cell.source.splitlines() if line.strip()), "")
            code = code.replace("`", "'")  # quoted in backticks here and on the page's box
            what = "wrote to stderr" if stderr else "printed warning text"
            return f"cell {index} (`{code[:60]}`) {what}: {first}; fix its cause, a page shows no warnings"
    return None


def execute_one(source: Path, spec_root: Path) -> tuple[nbformat.NotebookNode, Chapter]:
    """Execute one notebook, keeping whatever ran before a failure: (the notebook, its chapter). Its
    kernel's sockets are its own (`ip` is a path per notebook), so kernels may run side by side."""
    nb = jupytext.read(source)
    nb.metadata["kernelspec"] = {"name": KERNEL_NAME, "display_name": "demo-audit", "language": "python"}
    specs = KernelSpecManager(kernel_dirs=[str(spec_root)])
    km = KernelManager(
        kernel_name=KERNEL_NAME,
        kernel_spec_manager=specs,
        transport="ipc",
        ip=str(spec_root / f"kernel-{source.stem}"),
    )
    client = NotebookClient(
        nb,
        km=km,
        timeout=CELL_TIMEOUT,
        kernel_name=KERNEL_NAME,
        resources={"metadata": {"path": str(source.parent)}},
    )
    when, started, error = time.strftime("%Y-%m-%d %H:%M"), time.perf_counter(), None
    try:
        client.execute(cleanup_kc=True)  # the client does not own `km`: ask it to stop the kernel
    except CellExecutionError as exc:
        error = str(exc).strip().splitlines()[-1] if str(exc).strip() else repr(exc)
    except Exception as exc:  # noqa: BLE001 - a dead kernel or a timeout is reported, not raised
        error = f"{type(exc).__name__}: {exc}"
    error = error or noise(nb)
    seconds = time.perf_counter() - started
    return nb, Chapter(source.stem, title_of(nb) or source.stem, seconds, error, source, when)


def run_notebooks(
    outputs: Path, notebooks: Path, only: list[str] | None = None, jobs: int = 1
) -> list[Chapter]:
    """Execute every notebook into the book's source folder, each with its provenance box, `jobs`
    kernels at a time (each notebook reads the sweep, never another notebook's output)."""
    if jobs < 1:
        raise ValueError(f"jobs={jobs} is out of range: allowed integers >= 1")
    sources = notebook_sources(notebooks, only)
    if not sources:
        raise FileNotFoundError(f"no notebooks NN_*.py under {notebooks}")
    out_dir = layout.book_source_dir(outputs)
    shutil.rmtree(out_dir, ignore_errors=True)  # a chapter whose notebook is gone must go too
    out_dir.mkdir(parents=True)
    facts = sweep_facts(outputs, paper_grid(load_results(outputs)))
    chapters = []
    with tempfile.TemporaryDirectory(prefix="demo-audit-kernel-") as tmp:
        spec_root = write_kernelspec(Path(tmp), outputs)
        pool = ThreadPoolExecutor(jobs)
        try:
            runs = pool.map(functools.partial(execute_one, spec_root=spec_root), sources)  # in source order
            for i, (nb, chapter) in enumerate(runs, 1):
                box = provenance_box(facts, chapter_facts(chapter))
                nbformat.write(prepare(nb, chapter.stem, box), out_dir / f"{chapter.stem}.ipynb")
                chapters.append(chapter)
                state = f"FAILED: {chapter.error}" if chapter.error else "ok"
                print(f"[{i}/{len(sources)}] {chapter.stem}: {state} ({chapter.seconds:.1f} s)", flush=True)
        finally:
            pool.shutdown(cancel_futures=True)  # after Ctrl-C, the notebooks not yet started never start
    return chapters


def build_book(outputs: Path, chapters: list[Chapter]) -> BookBuild:
    """The landing page (computed from the sweep and the executed chapters), then the site."""
    results = paper_grid(load_results(outputs))
    landing = landing_page(outputs, results, chapters, layout.book_source_dir(outputs))
    return build_html(outputs, landing)


@one_line_errors("study.report.book")
def main(argv: list[str] | None = None) -> int:
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=fmt)
    parser.add_argument("--outputs", default="outputs", help="sweep folder (relative: from the project root)")
    parser.add_argument("--notebooks", default=str(PROJECT_ROOT / "notebooks"), help="folder of NN_*.py")
    parser.add_argument("--only", nargs="*", help="run only notebooks whose name starts with these prefixes")
    parser.add_argument(
        "--jobs", type=int, default=2, help="notebooks executed at a time (default 2: two cores)"
    )
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs {args.jobs} is out of range: allowed integers >= 1")
    try:
        notebook_sources(Path(args.notebooks).resolve(), args.only)  # a miss named before any work
    except ValueError as err:
        parser.error(str(err))
    outputs = Path(project_path(args.outputs)).resolve()
    if not outputs.is_dir():
        print(f"error: outputs folder {outputs} does not exist; run a sweep first", file=sys.stderr)
        return 2
    error, notes = prepare_sweep(outputs)  # a stale table refreshed, missing jobs named, none refused
    for note in notes:
        print(note, flush=True)
    if error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    started = time.perf_counter()
    chapters = run_notebooks(outputs, Path(args.notebooks).resolve(), args.only, args.jobs)
    book = build_book(outputs, chapters)
    for warning in book.warnings:
        print(f"book warning: {warning}", file=sys.stderr)
    total = time.perf_counter() - started
    print(f"book built in {book.seconds:.1f} s ({len(book.warnings)} warning(s)); all done in {total:.1f} s")
    failed = [c for c in chapters if c.error]
    for chapter in failed:
        print(f"error: page {chapter.stem} ({chapter.source}) failed: {chapter.error}", file=sys.stderr)
    if failed:
        names = ", ".join(c.stem for c in failed)
        print(f"error: notebook(s) failed: {names} (their pages show where)", file=sys.stderr)
    print(book.index)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
