"""report.html beside an audit: its notebook template executed on the audit's outputs, one offline page.

The book's machinery runs the template (`study.report.book.execute_one`: a kernel on this
interpreter, $DEMO_AUDIT_OUTPUTS pointing at the audit's folder, a cell that fails or warns
fails the page). The executed notebook is then written as one self-contained HTML file: the
outputs only (no code), images inline as data: URIs, the style in the page, no script, so it
opens from disk with no server and no network.
"""

from __future__ import annotations

import html
import re
import tempfile
from pathlib import Path

import nbformat
from markdown_it import MarkdownIt

from study.atomic import write_text
from study.report.book import execute_one, write_kernelspec

TEMPLATE = Path(__file__).with_name("templates") / "report.py"
REPORT = "report.html"  # beside audit.json
FIGURE_CLASS = "audit-figure"  # each figure of the page: <figure class="audit-figure"><img ...>
STYLE = """
body { font-family: system-ui, sans-serif; max-width: 64rem; margin: 2rem auto; padding: 0 1rem;
       color: #222; line-height: 1.45; }
figure { margin: 1rem 0; } figure img { max-width: 100%; }
table { border-collapse: collapse; margin: 0.5rem 0; }
td, th { border: 1px solid #ccc; padding: 0.2rem 0.5rem; }
pre { background: #f4f4f4; padding: 0.6rem; overflow-x: auto; white-space: pre-wrap; }
"""

_markdown = MarkdownIt("commonmark").enable("table")


def write_report(folder: Path) -> Path:
    """Execute the template on the audit in `folder` and write `folder`/report.html; returns its path.
    A template cell that fails raises RuntimeError naming it (no partial page is left)."""
    with tempfile.TemporaryDirectory(prefix="demo-audit-report-") as tmp:
        nb, chapter = execute_one(TEMPLATE, write_kernelspec(Path(tmp), folder.resolve()))
    if chapter.error:  # the kernel's traceback line carries terminal colours
        error = re.sub(r"\x1b\[[0-9;]*m", "", chapter.error)
        raise RuntimeError(f"report.html of {folder}: the report's notebook {TEMPLATE} failed: {error}")
    path = folder / REPORT
    write_text(path, render(nb, f"Audit of {folder.parent.name}/{folder.name}"))
    return path


def render(nb: nbformat.NotebookNode, title: str) -> str:
    """The executed notebook as one HTML page: markdown cells and every cell's outputs, no code."""
    parts = []
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            parts.append(_markdown.render(cell.source))
        elif cell.cell_type == "code":
            parts += [_output(out) for out in cell.get("outputs", [])]
    body = "\n".join(parts)
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
        f"<style>{STYLE}</style></head>\n<body>\n{body}\n</body></html>\n"
    )


def _output(out: nbformat.NotebookNode) -> str:
    if out.output_type == "stream":
        return f"<pre>{html.escape(''.join(out.text))}</pre>"
    if out.output_type == "error":  # never on a page that passed; kept so a failure is visible
        return f"<pre>{html.escape(out.ename)}: {html.escape(out.evalue)}</pre>"
    data = out.get("data", {})
    if "image/png" in data:
        png = "".join(data["image/png"]).replace("\n", "")
        return f'<figure class="{FIGURE_CLASS}"><img alt="figure" src="data:image/png;base64,{png}"></figure>'
    if "text/html" in data:
        return "".join(data["text/html"])
    if "text/markdown" in data:
        return _markdown.render("".join(data["text/markdown"]))
    return f"<pre>{html.escape(''.join(data.get('text/plain', '')))}</pre>"
