"""The book's parts without a sweep: notebook preparation, MyST tables, the provenance box, the
browser's missing-Chromium message. The end-to-end build and the browser run are in test_notebooks."""

from __future__ import annotations

from pathlib import Path

import jupytext
import matplotlib.pyplot
import nbformat
import numpy as np
import pandas as pd
import pytest

from study.pipeline.config import PROJECT_ROOT
from study.report import book, browser, figures, landing, myst, site


def _notebook() -> nbformat.NotebookNode:
    v4 = nbformat.v4
    glued = v4.new_output(
        "display_data",
        data={"image/png": "iVBOR", "text/plain": "<Figure>"},
        metadata={"scrapbook": {"name": "fig1", "mime_prefix": ""}},
    )
    plain = v4.new_output("display_data", data={"text/plain": "a table"})
    return v4.new_notebook(
        cells=[
            v4.new_markdown_cell("# A title\n\nThe introduction."),
            v4.new_code_cell("OUTPUTS = '../outputs'", metadata={"tags": ["parameters"]}),
            v4.new_code_cell("draw()", outputs=[glued, plain]),
            v4.new_code_cell("shown()", metadata={"tags": ["remove-input"]}),
            v4.new_markdown_cell(":::{glue:figure} fig1\n:name: fig-one\n\nA caption.\n:::"),
        ]
    )


def test_prepare_folds_code_pastes_figures_once_and_adds_the_box() -> None:
    nb = _notebook()
    book = site.prepare(nb, "01_x", "BOX")
    tags = [c.metadata.get("tags", []) for c in book.cells if c.cell_type == "code"]
    assert tags == [["parameters", "remove-cell"], ["hide-input"], ["remove-input"]]
    glued, plain = book.cells[3].outputs
    assert set(glued["data"]) == {site.GLUE_PREFIX + "image/png", site.GLUE_PREFIX + "text/plain"}
    assert glued["metadata"]["scrapbook"]["mime_prefix"] == site.GLUE_PREFIX
    assert plain["data"] == {"text/plain": "a table"}  # only glued outputs move
    assert [c.source for c in book.cells[:2]] == ["# A title\n\nThe introduction.", "BOX"]
    assert "hide-input" not in str(nb.cells[2].metadata)  # the executed notebook itself is untouched


def test_a_page_without_a_title_gets_its_name_as_title() -> None:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1")])
    book = site.prepare(nb, "07_extra", "BOX")
    assert [c.source for c in book.cells[:2]] == ["# 07_extra", "BOX"]
    assert site.title_of(book) == "07_extra"


def test_markdown_table_escapes_and_dashes() -> None:
    frame = pd.DataFrame(
        {"a|b": [0.12345, np.nan], "name": ["x|y", None]},
        index=pd.MultiIndex.from_tuples([("C1", "first"), ("C2", "second")], names=["claim", "cond"]),
    )
    lines = myst.markdown_table(frame, digits=2).splitlines()
    assert lines[0] == "| claim / cond | a\\|b | name |"
    assert lines[2] == "| C1 / first | 0.12 | x\\|y |"
    assert lines[3] == "| C2 / second | — | — |"


def test_table_is_a_numbered_myst_table_even_when_empty() -> None:
    md = myst.table(pd.DataFrame({"v": [1.0]}), "tab-x", "A caption").data
    assert md.startswith(":::{table} A caption\n:name: tab-x\n\n|") and md.rstrip().endswith(":::")
    empty = myst.table(pd.DataFrame(), "tab-y", "Nothing").data
    assert ":name: tab-y" in empty and "no rows" in empty


def test_provenance_box_lists_the_sweep_and_the_page(tmp_path: Path) -> None:
    chapter = landing.Chapter("01_x", "X", 2.5, None, tmp_path / "01_x.py", "2026-01-02 03:04")
    facts = [("Outputs", "`/o`"), ("Commit", "`abc`")]
    box = landing.provenance_box(facts, landing.chapter_facts(chapter))
    assert box.startswith(":::{admonition} How this was computed\n:class: note " + landing.BOX_CLASS)
    assert "- **Outputs:** `/o`" in box and "- **Commit:** `abc`" in box
    assert "executed 2026-01-02 03:04 in 2.5 s" in box


def test_commit_names_this_checkout() -> None:
    text = landing.commit()
    assert text.split()[0].isalnum() and len(text.split()[0]) == 10


def test_missing_chromium_fails_with_the_install_command(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(browser.BrowserMissing, match="apt-get install -y chromium"):
        browser.find_chromium()


@pytest.mark.parametrize(
    "source", sorted(book.notebook_sources(PROJECT_ROOT / "notebooks")), ids=lambda p: p.stem
)
def test_every_notebook_source_has_its_paired_ipynb_in_sync(source: Path) -> None:
    paired = source.with_suffix(".ipynb")
    assert paired.exists(), f"{paired.name} is missing: run `jupytext --to ipynb {source}`"
    cells = [(c.cell_type, c.source) for c in jupytext.read(source).cells]
    assert cells == [(c.cell_type, c.source) for c in jupytext.read(paired).cells], (
        f"{paired.name} is out of date: run `jupytext --update --to ipynb {source}`"
    )


@pytest.mark.parametrize("names", [["a", "b", "c", "d"], []])
def test_panel_grid_gives_one_panel_per_name_and_notes_an_empty_grid(names: list[str]) -> None:
    fig, panels = figures.panel_grid(names, "nothing swept", panel_size=(3, 2))
    assert [name for _, name in panels] == names
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(fig.axes) == 3 * max(1, -(-len(names) // 3))
    assert len(visible) == max(1, len(names))
    if not names:
        assert [t.get_text() for t in visible[0].texts] == ["nothing swept"]
    matplotlib.pyplot.close(fig)


def test_noise_finds_stderr_and_warning_text_and_passes_quiet_outputs() -> None:
    v4 = nbformat.v4
    result = v4.new_output("execute_result", data={"text/plain": "0.5"}, execution_count=1)
    quiet = v4.new_notebook(cells=[v4.new_markdown_cell("# T"), v4.new_code_cell("x", outputs=[result])])
    assert book.noise(quiet) is None
    stderr = v4.new_output(
        "stream", name="stderr", text="\n/x.py:7: UserWarning: empty legend\n  ax.legend()\n"
    )
    noisy = v4.new_notebook(cells=[*quiet.cells, v4.new_code_cell("\nax.legend()", outputs=[stderr])])
    assert book.noise(noisy).startswith(
        "cell 2 (`ax.legend()`) wrote to stderr: /x.py:7: UserWarning: empty legend;"
    )
    printed = v4.new_output("stream", name="stdout", text="FutureWarning: a deprecated call\n")
    assert "cell 0 (`f()`) printed warning text: FutureWarning" in book.noise(
        v4.new_notebook(cells=[v4.new_code_cell("f()", outputs=[printed])])
    )


def test_a_cell_writing_to_stderr_fails_the_build_naming_page_cell_and_text(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Two real kernels on two tiny notebooks; the site build is stubbed (test_notebooks builds one)."""
    notebooks, outputs = tmp_path / "notebooks", tmp_path / "outputs"
    notebooks.mkdir(), outputs.mkdir()
    (notebooks / "00_quiet.py").write_text('# %% [markdown]\n# # Quiet\n\n# %%\nprint("a result")\n')
    noisy = '# %%\nimport sys\n\nTEXT = "the first line\\nthe second"\n\n# %%\nsys.stderr.write(TEXT)\n'
    (notebooks / "01_noisy.py").write_text(noisy)
    index = tmp_path / "index.html"
    monkeypatch.setattr(book, "build_book", lambda outputs, chapters: site.BookBuild(index, 0.0))
    monkeypatch.setattr(book, "prepare_sweep", lambda outputs: (None, []))  # no sweep: only the pages run
    code = book.main(["--outputs", str(outputs), "--notebooks", str(notebooks), "--jobs", "2"])
    out, err = capsys.readouterr()
    assert code == 1 and out.strip().splitlines()[-1] == str(index)
    assert "00_quiet: ok" in out and "00_quiet" not in err
    assert "error: page 01_noisy" in err
    assert "cell 1 (`sys.stderr.write(TEXT)`)" in err and "wrote to stderr: the first line;" in err
    assert "the second" not in err
    executed = nbformat.read(outputs / "paper" / "source" / "01_noisy.ipynb", as_version=4)
    shown = [out.get("name") for cell in executed.cells for out in cell.get("outputs", [])]
    assert "stderr" in shown  # the page still shows where
