"""Figures of the executable paper: ROC curves from saved scores, family marks, saving, empty-panel notes."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from study.data.demos import CLEAN
from study.metrics import LABELS, family_of, roc_curve
from study.pipeline import layout
from study.report.results import load_scores, reported_detectors, seeds_of


def roc_table(outputs: Path, results: pd.DataFrame, regime: str) -> pd.DataFrame:
    """Long table (metric, seed, fpr, tpr) of ROC curves, clean = positive, for the jobs that exist."""
    frames = []
    for metric in reported_detectors(results):
        for seed in seeds_of(results[(results["regime"] == regime) & (results["metric"] == metric)]):
            scores = load_scores(outputs, results, regime, metric, seed)
            if scores is None:
                continue
            is_clean = (scores["defect"] == CLEAN).to_numpy()
            if is_clean.all() or not is_clean.any():
                continue
            fpr, tpr = roc_curve(scores["score"].to_numpy(), is_clean)
            frames.append(pd.DataFrame({"metric": LABELS[metric], "seed": seed, "fpr": fpr, "tpr": tpr}))
    if not frames:
        return pd.DataFrame(columns=["metric", "seed", "fpr", "tpr"])
    return pd.concat(frames, ignore_index=True)


def figures_dir(outputs: Path) -> Path:
    path = layout.figures_dir(outputs)
    path.mkdir(parents=True, exist_ok=True)
    return path


def save_figure(fig, outputs: Path, name: str) -> list[Path]:  # noqa: ANN001 - a matplotlib Figure
    """Save a figure as PNG and PDF under <outputs>/figures/ (the paper's figures are both)."""
    paths = [figures_dir(outputs) / f"{name}.{ext}" for ext in ("png", "pdf")]
    for path in paths:
        fig.savefig(path, bbox_inches="tight", dpi=150)
    return paths


def panel_grid(names: list[str], empty: str, panel_size: tuple[float, float], columns: int = 3):  # noqa: ANN201
    """A figure with one panel per name (rows of `columns`, shared y), spare panels hidden; with no
    names, one panel carrying the note `empty`. Returns the figure and the (axes, name) pairs."""
    import matplotlib.pyplot as plt

    rows = max(1, -(-len(names) // columns))
    width, height = panel_size
    fig, axes = plt.subplots(
        rows, columns, figsize=(width * columns, height * rows), sharey=True, squeeze=False
    )
    for ax in axes.flat[len(names) :]:
        ax.set_visible(False)
    if not names:
        axes.flat[0].set_visible(True)
        note_figure(axes.flat[0], empty)
    return fig, list(zip(axes.flat, names, strict=False))


def note_figure(ax, text: str) -> None:  # noqa: ANN001 - a matplotlib Axes
    """Mark an empty panel so a missing job shows up as a note, not as a blank or a crash."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=10, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


FAMILY_MARKERS = {
    "action-only": "o",
    "state-aware": "s",
    "policy-aware": "^",
    "structural-aware": "v",
    "reference": "D",
}


def mark_families(ax, keys: list[str]) -> None:  # noqa: ANN001 - a matplotlib Axes
    """Name each family above its run of categorical x positions (0..n-1, in `keys`' order),
    with a dotted line between runs, so a figure shows which family each metric belongs to."""
    families = [family_of(k) for k in keys]
    start = 0
    for i in range(1, len(keys) + 1):
        if i < len(keys) and families[i] == families[start]:
            continue
        ax.text(
            (start + i - 1) / 2,
            1.01,
            families[start],
            transform=ax.get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=8,
            color="0.3",
        )
        if i < len(keys):
            ax.axvline(i - 0.5, ls=":", color="0.6", lw=1)
        start = i
