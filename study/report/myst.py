"""Numbered, captioned figures and tables for the book, written by the notebooks' code.

A figure is saved (PNG and PDF) and glued with myst-nb under its file name; the prose
places it with a `{glue:figure}` block that gives it a label and a caption. A table is
shown as a MyST `{table}` directive, so the book numbers it and the prose can point at
it with {numref}. In Jupyter both still show where they are made.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from IPython.display import Markdown

from study.report.figures import save_figure


def figure(fig, outputs: Path, name: str) -> None:  # noqa: ANN001 - a matplotlib Figure
    """Save `fig` as <outputs>/figures/<name>.{png,pdf}, glue it as `name`, and close it."""
    import matplotlib.pyplot as plt
    from myst_nb import glue

    save_figure(fig, outputs, name)
    glue(name, fig, display=True)  # shown here in Jupyter; the book shows it where it is pasted
    plt.close(fig)


def _cell(value: object, digits: int) -> str:
    if value is None or value is pd.NA:
        text = "—"
    elif isinstance(value, float | np.floating):
        text = f"{value:.{digits}f}" if np.isfinite(value) else "—"
    else:
        text = str(value)
    return text.replace("|", "\\|").replace("\n", " ")


def _header(name: object) -> str:
    if isinstance(name, tuple):
        return " ".join(str(n) for n in name if str(n))
    return "" if name is None else str(name)


def markdown_table(frame: pd.DataFrame, digits: int = 3, index: bool = True) -> str:
    """A pipe table of `frame`; floats at `digits` decimals, missing values as a dash."""
    index_name = " / ".join(str(n) for n in frame.index.names if n is not None)
    names = ([index_name] if index else []) + [_header(c) for c in frame.columns]
    lines = ["| " + " | ".join(_cell(n, digits) for n in names) + " |", "|" + "---|" * len(names)]
    for key, row in frame.iterrows():
        name = " / ".join(map(str, key)) if isinstance(key, tuple) else key  # a MultiIndex row
        cells = ([_cell(name, digits)] if index else []) + [_cell(v, digits) for v in row.tolist()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table(frame: pd.DataFrame, label: str, caption: str, digits: int = 3, index: bool = True) -> Markdown:
    """`frame` as a numbered table with a caption, labelled `label` for {numref}`label`."""
    if frame.empty:
        body = "| |\n|---|\n| _no rows in this sweep_ |"
    else:
        body = markdown_table(frame, digits, index)
    return Markdown(f":::{{table}} {caption}\n:name: {label}\n\n{body}\n:::\n")
