"""Build the book: executed notebooks + a landing page -> one Sphinx site (myst-nb, book theme).

The notebooks are never edited for the book; their executed copies are prepared here:
- every code cell is folded (myst-nb's `hide-input` tag: one click opens it), except cells
  a notebook tags otherwise; the papermill `parameters` cell is left out;
- a glued output (a figure) appears once, where the prose pastes it with `{glue:figure}`,
  not also under the code that made it;
- a "How this was computed" box follows the page's introduction.
Chapters are the executed notebooks in file-name order, so a new `NN_name.py` is a new
chapter. Sphinx runs in-process with execution off (the notebooks already ran), offline.
"""

from __future__ import annotations

import io
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from study.pipeline import layout

FOLDED = "hide-input"
KEEP_AS_TAGGED = {"hide-input", "hide-output", "hide-cell", "remove-input", "remove-cell", "show-input"}
GLUE_PREFIX = "application/papermill.record/"  # how myst-nb stores a glued value it does not display

SPHINX_CONFIG: dict[str, object] = {
    "project": "demo-audit",
    "author": "the demo-audit authors",
    "html_title": "demo-audit: the executable paper",
    "extensions": ["myst_nb"],
    "html_theme": "sphinx_book_theme",
    "html_theme_options": {
        "home_page_in_toc": True,  # the landing page is the first entry of the navigation
        "show_navbar_depth": 1,
        "show_toc_level": 2,
        "use_download_button": True,  # each page offers its executed .ipynb
        "navbar_persistent": [],  # the sidebar has the search field; no second one in a header bar
    },
    "html_context": {"default_mode": "light"},  # unset, the theme logs a console error
    "numfig": True,  # figures and tables numbered per chapter: "Figure 2.1"
    "numfig_format": {"figure": "Figure %s", "table": "Table %s", "code-block": "Listing %s"},
    "myst_enable_extensions": ["colon_fence"],  # ::: fences read as plain text in Jupyter
    "nb_execution_mode": "off",  # `study.report.book` executed every notebook already
    "nb_render_markdown_format": "myst",  # markdown outputs may hold tables with labels, refs
    "nb_merge_streams": True,
    "exclude_patterns": ["**.ipynb_checkpoints"],
    "language": "en",
}


@dataclass
class BookBuild:
    index: Path
    seconds: float
    warnings: list[str] = field(default_factory=list)


def fold_code(nb: nbformat.NotebookNode) -> None:
    """Fold every code cell behind a click; drop the parameters cell (it only names a default)."""
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        tags = cell.metadata.setdefault("tags", [])
        if "parameters" in tags and "remove-cell" not in tags:
            tags.append("remove-cell")
        elif not KEEP_AS_TAGGED & set(tags):
            tags.append(FOLDED)


def paste_only(nb: nbformat.NotebookNode) -> None:
    """Glued outputs shown in Jupyter are shown in the book only where the prose pastes them."""
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            book = out.get("metadata", {}).get("scrapbook")
            if book is None or book.get("mime_prefix"):
                continue
            out["data"] = {GLUE_PREFIX + k: v for k, v in out.get("data", {}).items()}
            book["mime_prefix"] = GLUE_PREFIX


def title_of(nb: nbformat.NotebookNode) -> str | None:
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
            return None
    return None


def insert_box(nb: nbformat.NotebookNode, stem: str, box: str) -> None:
    """Put `box` after the introduction (the first markdown cell); add a title if there is none."""
    if title_of(nb) is None:
        nb.cells.insert(0, nbformat.v4.new_markdown_cell(f"# {stem}"))
    first = next(i for i, c in enumerate(nb.cells) if c.cell_type == "markdown")
    nb.cells.insert(first + 1, nbformat.v4.new_markdown_cell(box))


def prepare(nb: nbformat.NotebookNode, stem: str, box: str) -> nbformat.NotebookNode:
    """The book's copy of an executed notebook (the notebook itself is left as executed)."""
    book = nbformat.from_dict(nb)
    fold_code(book)
    paste_only(book)
    insert_box(book, stem, box)
    return book


def build_html(outputs: Path, landing: str) -> BookBuild:
    """Write the landing page next to the prepared notebooks and build the site from scratch."""
    from sphinx.application import Sphinx  # imported here: a slow import the runner needs once
    from sphinx.util.console import nocolor

    nocolor()  # warnings are printed and tested as plain text

    source, html = layout.book_source_dir(outputs), layout.book_html_dir(outputs)
    (source / "index.md").write_text(landing, encoding="utf-8")
    doctrees = layout.paper_dir(outputs) / ".doctrees"
    for stale in (html, doctrees, html.parent / "jupyter_execute"):
        shutil.rmtree(stale, ignore_errors=True)
    status, warnings = io.StringIO(), io.StringIO()
    started = time.perf_counter()
    app = Sphinx(
        str(source),
        None,  # no conf.py: the whole configuration is SPHINX_CONFIG
        str(html),
        str(doctrees),
        "html",
        confoverrides=dict(SPHINX_CONFIG),
        status=status,
        warning=warnings,
        freshenv=True,
    )
    app.build(force_all=True)
    if app.statuscode:
        raise RuntimeError(f"sphinx failed (exit {app.statuscode}):\n{warnings.getvalue()[-3000:]}")
    lines = [w for w in warnings.getvalue().splitlines() if "WARNING" in w or "ERROR" in w]
    return BookBuild(layout.book_index(outputs), time.perf_counter() - started, lines)
