"""What report.html shows, read from an audit's saved outputs (audit.json, scores.csv) and its dataset.

The report's notebook (`study/audit/templates/report.py`) calls these; each figure function draws
on one axes, so the page is its figures in order. Scores are read as saved, never recomputed;
the dataset is read again only for the episodes' lengths and paths, which no output holds.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.patches import Patch
from omegaconf import OmegaConf

from study.audit.config import DatasetConfig, ExportConfig
from study.audit.job import load_dataset
from study.data.formats import Episodes, dataset_format
from study.metrics.detection import auroc
from study.pipeline.layout import AUDIT_RESULT, CONFIG, SCORES
from study.report.bootstrap import BOOT_SEED, ci

CURVE_ABOVE = 500  # episodes: more bars than pixels, so a sorted-score curve instead
KEPT, DROPPED = "#2a9d58", "#c8453b"  # the recording's green and red ends
N_LOWEST = 3  # lowest-scored episodes drawn beside the median one


@dataclass
class AuditOutputs:
    """An audit's saved outputs, one score column per metric whichever kind of audit wrote them."""

    folder: Path
    result: dict[str, Any]
    table: pd.DataFrame  # episode_id, <m>, <m>_rank, <m>_kept per metric, label if any
    metrics: list[str]

    @property
    def per_metric(self) -> dict[str, dict[str, Any]]:
        """audit.json's per-metric block; a single-metric audit keeps it at the top level."""
        return self.result.get("per_metric") or {self.result["metric"]: self.result}

    @property
    def labelled(self) -> bool:
        return "label" in self.table and bool((self.table["label"] != "").any())


def load_outputs(folder: Path) -> AuditOutputs:
    result = json.loads((folder / AUDIT_RESULT).read_text())
    table = pd.read_csv(folder / SCORES, dtype={"episode_id": str, "label": str})
    if "label" in table:
        table["label"] = table["label"].fillna("")
    metrics = list(result.get("metrics") or [result["metric"]])
    if "score" in table:  # a single-metric scores.csv: score, rank, kept
        (name,) = metrics
        table = table.rename(columns={"score": name, "rank": f"{name}_rank", "kept": f"{name}_kept"})
    return AuditOutputs(folder, result, table, metrics)


def read_episodes_of(outputs: AuditOutputs) -> Episodes:
    """The audited dataset, read as the audit read it: its config.yaml's dataset node (a format's own
    reader options too, JIGSAWS's task), else audit.json's features (an audit written without one)."""
    data = outputs.result["dataset"]
    if (outputs.folder / CONFIG).is_file():
        node = OmegaConf.load(outputs.folder / CONFIG).dataset
        cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(DatasetConfig), node))
        cfg.path = data["path"]  # resolved when audited: the report may run from another folder
    else:
        cfg = DatasetConfig(data["format"], data["path"], state=data["state"], action=data["action"])
    cfg.fps = data["fps"]
    return load_dataset(cfg)


def summary(outputs: AuditOutputs, episodes: Episodes) -> pd.DataFrame:
    data = outputs.result["dataset"]
    lengths = np.array([len(s) for s in episodes.states])
    rows = {
        "dataset": f"{data['name']} ({data['format']}): {data['path']}",
        "episodes": f"{data['n_episodes']} ({data['n_frames']} frames)",
        "episode length": f"min {lengths.min()}, median {np.median(lengths):g}, max {lengths.max()} steps",
        "state read": f"{' + '.join(data['state'])} ({len(data['state_columns'])} columns)",
        "action read": f"{' + '.join(data['action'])} ({len(data['action_columns'])} columns)",
        "frame rate": "not recorded" if data["fps"] is None else f"{data['fps']:g} fps",
        "kept": f"the best {outputs.result['keep_fraction']:.0%} by each metric",
    }
    return pd.DataFrame({"": list(rows.values())}, index=list(rows))


def ranked(ax: Axes, outputs: AuditOutputs, metric: str) -> None:
    """The episodes by score, best first, coloured kept / dropped (a curve above CURVE_ABOVE)."""
    table = outputs.table.sort_values(f"{metric}_rank")
    scores, kept = table[metric].to_numpy(float), table[f"{metric}_kept"].to_numpy(bool)
    x = np.arange(1, len(table) + 1)
    if len(table) > CURVE_ABOVE:
        ax.plot(x, scores, color="black", lw=1)
        ax.fill_between(x, scores, scores.min(), where=kept, color=KEPT, alpha=0.5, label="kept")
        ax.fill_between(x, scores, scores.min(), where=~kept, color=DROPPED, alpha=0.5, label="dropped")
    else:
        ax.bar(x, scores, color=np.where(kept, KEPT, DROPPED), width=1.0)
    ax.set(xlabel="rank (1 = looks best)", ylabel=f"{metric} score", title=f"{metric}: episodes by score")
    handles = [
        Patch(color=KEPT, label=f"kept ({kept.sum()})"),
        Patch(color=DROPPED, label=f"dropped ({(~kept).sum()})"),
    ]
    ax.legend(handles=handles, loc="upper right")


def auroc_ci(scores: np.ndarray, good: np.ndarray, n_boot: int = 1000) -> tuple[float, float, float]:
    """AUROC of good against bad episodes and its 95% bootstrap interval (episodes resampled per class)."""
    rng = np.random.default_rng(BOOT_SEED)
    pos, neg = np.flatnonzero(good), np.flatnonzero(~good)
    samples = np.empty(n_boot)
    for b in range(n_boot):
        pick = np.concatenate([rng.choice(pos, len(pos)), rng.choice(neg, len(neg))])
        samples[b] = auroc(scores[pick], good[pick])
    low, high = ci(samples)
    return auroc(scores, good), low, high


def by_label(ax: Axes, outputs: AuditOutputs, metric: str) -> str:
    """The score distribution of each label, titled with the AUROC of good against bad and its CI
    (returned as text too, for the page)."""
    table = outputs.table[outputs.table["label"] != ""]
    labels = sorted(table["label"].unique())
    groups = [table.loc[table["label"] == label, metric].to_numpy(float) for label in labels]
    ax.boxplot(groups, tick_labels=labels, vert=False)
    detection = outputs.per_metric[metric].get("detection") or {}
    title = f"{metric} by label"
    positive = set(detection.get("positive", []))
    good = table["label"].isin(positive).to_numpy()
    if good.any() and not good.all():
        value, low, high = auroc_ci(table[metric].to_numpy(float), good)
        title += f": AUROC {value:.3f} [{low:.3f}, {high:.3f}] (good = {', '.join(sorted(positive))})"
    ax.set(xlabel=f"{metric} score", title=title)
    return title


def length_table(outputs: AuditOutputs) -> pd.DataFrame:
    """Each metric's Spearman with episode length and its severity, as audit.json records them."""
    rows = {
        m: {
            "Spearman r with length": r["length_spearman"],
            "severity": r["length_confound"] or r["length_note"],
        }
        for m, r in outputs.per_metric.items()
    }
    return pd.DataFrame.from_dict(rows, orient="index").round(3)


def correlations(ax: Axes, outputs: AuditOutputs) -> None:
    """The metrics' Spearman rank correlations (audit.json's rank_correlation) as a heatmap."""
    table = outputs.result["rank_correlation"]
    names = list(table)
    values = np.array([[np.nan if table[a][b] is None else table[a][b] for b in names] for a in names])
    image = ax.imshow(values, vmin=-1, vmax=1, cmap="RdBu")
    ax.set_xticks(range(len(names)), names, rotation=45, ha="right")
    ax.set_yticks(range(len(names)), names)
    for i in range(len(names)):
        for j in range(len(names)):
            text = "—" if np.isnan(values[i, j]) else f"{values[i, j]:.2f}"
            ax.text(j, i, text, ha="center", va="center", fontsize=8)
    ax.figure.colorbar(image, ax=ax, label="Spearman r")
    ax.set_title("rank correlation between the metrics")


def paths(ax: Axes, outputs: AuditOutputs, episodes: Episodes, metric: str) -> None:
    """The lowest-scored episodes' paths (first two xyz columns) beside the median episode's."""
    xyz = [0, 1] if episodes.states[0].shape[1] >= 2 else [0, 0]  # the recording's first columns
    table = outputs.table.sort_values(f"{metric}_rank")
    index = {i: n for n, i in enumerate(episodes.ids)}
    median = table.iloc[len(table) // 2]["episode_id"]
    for n, episode in enumerate(reversed(list(table["episode_id"].iloc[-N_LOWEST:]))):
        state = episodes.states[index[episode]]
        ax.plot(
            state[:, xyz[0]], state[:, xyz[1]], color=DROPPED, alpha=1 - 0.25 * n, label=f"{episode} (low)"
        )
    state = episodes.states[index[median]]
    ax.plot(state[:, xyz[0]], state[:, xyz[1]], color="black", lw=2, label=f"{median} (median)")
    names = outputs.result["dataset"]["state_columns"]
    ax.set(xlabel=names[xyz[0]], ylabel=names[xyz[1]], title=f"{metric}: lowest-scored paths and the median")
    ax.legend(fontsize=8)


def commands(outputs: AuditOutputs, episodes: Episodes) -> str:
    """Markdown: the commands that apply each metric's keep-list in the dataset's own tools."""
    data, exports = outputs.result["dataset"], outputs.result.get("exports") or {}
    fmt = dataset_format(data["format"])
    lines = []
    for metric in outputs.metrics:
        kept = set(outputs.table.loc[outputs.table[f"{metric}_kept"], "episode_id"])
        if fmt.keep_list == "drop_list" and fmt.edit_command is not None:
            dropped = [n for n, i in zip(episodes.indices, episodes.ids, strict=True) if i not in kept]
            command = fmt.edit_command(episodes.source, data["name"], dropped) if dropped else None
            lines += [
                f"**{metric}** (LeRobot >= 0.5.0):",
                "",
                "```",
                command or "# nothing to drop",
                "```",
                "",
            ]
        elif fmt.keep_list == "filter_keys":
            key = ExportConfig().mask_name(metric)
            where = exports.get("filter_key_file") or "CURATED.hdf5"  # API audits: write_keep_lists' copy
            lines += [
                f"**{metric}**: the mask mask/{key} in {where}; train robomimic (>= 0.3) on it:",
                "",
                "```",
                f'# in CONFIG.json: "train": {{"hdf5_filter_key": "{key}", ...}}',
                f"python robomimic/scripts/train.py --config CONFIG.json --dataset {where}",
                "```",
                "",
            ]
    return "\n".join(lines) or "This format has no curation tool: scores.csv is the keep-list."
