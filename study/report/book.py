"""Execute the executable paper's notebooks on one sweep and export them to HTML.

    python -m study.report.book --outputs DIR [--notebooks notebooks] [--only 01_detection]

Each `notebooks/NN_*.py` (jupytext py:percent, the source of truth) is turned into a
notebook, executed by a kernel running *this* interpreter (a throwaway kernelspec in a
temporary folder, so nothing is registered globally and no other Python is picked up),
with $DEMO_AUDIT_OUTPUTS pointing at DIR. Executed .ipynb and .html land in DIR/paper/
with an index.html linking them. Exits 1 naming every notebook that failed.
"""

from __future__ import annotations

import argparse
import html
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import jupytext
import nbformat
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError
from nbconvert import HTMLExporter

from study.pipeline.config import PROJECT_ROOT, project_path
from study.report.results import OUTPUTS_ENV

KERNEL_NAME = "demo-audit-python"
CELL_TIMEOUT = 600


def notebook_sources(folder: Path, only: list[str] | None = None) -> list[Path]:
    """The numbered notebook sources in run order, optionally only those whose stem starts with a prefix."""
    paths = sorted(p for p in folder.glob("[0-9][0-9]_*.py"))
    if only:
        paths = [p for p in paths if any(p.stem.startswith(o) for o in only)]
    return paths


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


def _title(nb: nbformat.NotebookNode, fallback: str) -> str:
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return fallback


def execute_one(source: Path, out_dir: Path, spec_root: Path) -> tuple[str, float, str | None]:
    """Execute one notebook, always save .ipynb and .html (even a partial one); (title, seconds, error)."""
    nb = jupytext.read(source)
    nb.metadata["kernelspec"] = {"name": KERNEL_NAME, "display_name": "demo-audit", "language": "python"}
    specs = KernelSpecManager(kernel_dirs=[str(spec_root)])
    km = KernelManager(
        kernel_name=KERNEL_NAME, kernel_spec_manager=specs, transport="ipc", ip=str(spec_root / "kernel")
    )
    client = NotebookClient(
        nb,
        km=km,
        timeout=CELL_TIMEOUT,
        kernel_name=KERNEL_NAME,
        resources={"metadata": {"path": str(source.parent)}},
    )
    started, error = time.perf_counter(), None
    try:
        client.execute()
    except CellExecutionError as exc:
        error = str(exc).strip().splitlines()[-1] if str(exc).strip() else repr(exc)
    except Exception as exc:  # noqa: BLE001 - a dead kernel or a timeout is reported, not raised
        error = f"{type(exc).__name__}: {exc}"
    seconds = time.perf_counter() - started
    nbformat.write(nb, out_dir / f"{source.stem}.ipynb")
    body, _ = HTMLExporter().from_notebook_node(nb)
    (out_dir / f"{source.stem}.html").write_text(body, encoding="utf-8")
    return _title(nb, source.stem), seconds, error


def write_index(out_dir: Path, entries: list[tuple[str, str, float, str | None]], outputs: Path) -> Path:
    """index.html: one link per notebook, with its run time and, if it failed, why."""
    items = []
    for stem, title, seconds, error in entries:
        status = f" — <b>failed</b>: {html.escape(error)}" if error else ""
        items.append(
            f'<li><a href="{stem}.html">{html.escape(title)}</a> '
            f'(<a href="{stem}.ipynb">ipynb</a>, {seconds:.1f} s){status}</li>'
        )
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>demo-audit: executable paper</title></head>"
        f"<body><h1>demo-audit: executable paper</h1><p>Outputs: <code>{html.escape(str(outputs))}</code>; "
        f"built {time.strftime('%Y-%m-%d %H:%M')}.</p><ol>{''.join(items)}</ol></body></html>"
    )
    path = out_dir / "index.html"
    path.write_text(page, encoding="utf-8")
    return path


def run_notebooks(outputs: Path, notebooks: Path, only: list[str] | None = None) -> list[str]:
    """Execute and export every notebook; returns the stems of those that failed."""
    sources = notebook_sources(notebooks, only)
    if not sources:
        raise FileNotFoundError(f"no notebooks NN_*.py under {notebooks}")
    out_dir = outputs / "paper"
    out_dir.mkdir(parents=True, exist_ok=True)
    entries, failed = [], []
    with tempfile.TemporaryDirectory(prefix="demo-audit-kernel-") as tmp:
        spec_root = write_kernelspec(Path(tmp), outputs)
        for i, source in enumerate(sources, 1):
            title, seconds, error = execute_one(source, out_dir, spec_root)
            entries.append((source.stem, title, seconds, error))
            state = f"FAILED: {error}" if error else "ok"
            print(f"[{i}/{len(sources)}] {source.stem}: {state} ({seconds:.1f} s)", flush=True)
            if error:
                failed.append(source.stem)
    write_index(out_dir, entries, outputs)
    return failed


def main(argv: list[str] | None = None) -> int:
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=fmt)
    parser.add_argument("--outputs", default="outputs", help="sweep folder (relative: from the project root)")
    parser.add_argument("--notebooks", default=str(PROJECT_ROOT / "notebooks"), help="folder of NN_*.py")
    parser.add_argument("--only", nargs="*", help="run only notebooks whose name starts with these prefixes")
    args = parser.parse_args(argv)
    outputs = Path(project_path(args.outputs)).resolve()
    if not outputs.is_dir():
        print(f"error: outputs folder {outputs} does not exist; run a sweep first", file=sys.stderr)
        return 2
    started = time.perf_counter()
    failed = run_notebooks(outputs, Path(args.notebooks).resolve(), args.only)
    total = time.perf_counter() - started
    if failed:
        print(f"error: notebook(s) failed: {', '.join(failed)} (see {outputs / 'paper'})", file=sys.stderr)
        return 1
    print(f"done in {total:.1f} s: open {outputs / 'paper' / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
