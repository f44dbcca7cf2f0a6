"""Rerun recording of one audit: each shown episode's path coloured by its score, and the score table.

Entity tree (the study's names, where they mean the same thing):

    demos/<id>/ee         3-D path of the chosen state columns, coloured by score rank (red = lowest,
                          green = highest); AnyValues episode_id, score, rank, kept, label
    demos/<id>/action     the episode's actions on the `step` timeline
    curation/scores       one row per episode on the `rank` timeline (the score table)
    curation/table        the same table as markdown;  curation/summary  the audit's headline numbers
    dataset               AnyValues: the state and action features read, and one name per column

At most `caps.max_demos` episodes are drawn: the lowest-ranked half of that
budget (the ones to look at) and the rest evenly spaced over the other ranks.
The file is written to a temporary sibling and renamed when complete.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import rerun as rr

from study.data.formats import Episodes
from study.recording.blueprint import audit_blueprint
from study.recording.stream import RerunConfig, _style, recording_file
from study.recording.style import ACTION_COLORS, EE_RADIUS, score_colors
from study.recording.viewer import open_viewer


def shown_episodes(table: pd.DataFrame, budget: int) -> list[str]:
    """Episode ids to draw, by rank: all when they fit, else the worst half-budget plus an even spread."""
    ranked = list(table.sort_values("rank")["episode_id"].astype(str))
    if len(ranked) <= budget:
        return ranked
    worst = ranked[len(ranked) - budget // 2 :]
    rest = ranked[: len(ranked) - budget // 2]
    spread = np.unique(np.linspace(0, len(rest) - 1, budget - len(worst)).round().astype(int))
    return [rest[i] for i in spread] + worst


def _xyz(states: np.ndarray, columns: Sequence[int] | None) -> np.ndarray:
    """(T, 3) float32 path: the chosen columns (default the first three), zero-padded to 3-D."""
    picked = states[:, list(columns)] if columns is not None else states[:, :3]
    return np.pad(picked, ((0, 0), (0, 3 - picked.shape[1]))).astype(np.float32)


def write_audit_recording(
    path: Path,
    *,
    name: str,
    episodes: Episodes,
    table: pd.DataFrame,
    xyz_columns: Sequence[int] | None,
    caps: RerunConfig,
    summary: str,
) -> None:
    """Write the audit's `.rrd` atomically; `table` holds episode_id, score, rank, kept (and maybe label)."""
    table = table.assign(episode_id=table["episode_id"].astype(str)).sort_values("rank")
    shown = shown_episodes(table, max(1, caps.max_demos))
    worst, best = str(table["episode_id"].iloc[-1]), str(table["episode_id"].iloc[0])
    with recording_file(path, f"audit_{name}", audit_blueprint(worst=worst, best=best)) as rec:
        _log_features(rec, episodes)
        _log_episodes(rec, episodes, table, shown, xyz_columns)
        _log_table(rec, table, summary)
    if caps.mode == "spawn":
        open_viewer(Path(path))


def _log_episodes(
    rec: rr.RecordingStream,
    episodes: Episodes,
    table: pd.DataFrame,
    shown: list[str],
    xyz: Sequence[int] | None,
) -> None:
    position = {i: n for n, i in enumerate(episodes.ids)}
    rows = table.set_index("episode_id")
    n = len(table)
    colors = dict(
        zip(table["episode_id"], score_colors(1.0 - (table["rank"] - 1) / max(1, n - 1)), strict=True)
    )
    width = episodes.actions[0].shape[1]
    action_colors = [ACTION_COLORS[i % len(ACTION_COLORS)] for i in range(width)]
    action_style = _style(rr.SeriesLines, colors=action_colors, names=list(episodes.action_names), widths=1.5)
    labels = rows["label"] if "label" in rows else None
    for episode in shown:
        states, actions = episodes.states[position[episode]], episodes.actions[position[episode]]
        row = rows.loc[episode]
        label = "" if labels is None else str(labels.loc[episode])
        facts = rr.AnyValues(
            episode_id=pa.array([episode]),
            score=pa.array([float(row["score"])]),
            rank=pa.array([int(row["rank"])], pa.int64()),
            kept=pa.array([bool(row["kept"])]),
            label=pa.array([label]),
        )
        text = f"{episode} rank {int(row['rank'])} {'kept' if row['kept'] else 'dropped'}" + (
            f" ({label})" if label else ""
        )
        strip = rr.LineStrips3D(
            [_xyz(states, xyz)], colors=[colors[episode]], radii=EE_RADIUS, labels=[text], show_labels=False
        )
        rec.log(f"demos/{episode}/ee", strip, facts, static=True)
        rec.log(f"demos/{episode}/action", action_style, static=True)
        rec.send_columns(
            f"demos/{episode}/action",
            indexes=[rr.TimeColumn("step", sequence=np.arange(len(actions), dtype=np.int64))],
            columns=rr.Scalars.columns(scalars=actions.astype(np.float32)),
        )


def _log_features(rec: rr.RecordingStream, episodes: Episodes) -> None:
    """Which features the audit read: the scores mean something only for the columns they came from."""
    width = episodes.states[0].shape[1]
    state_columns = episodes.state_names or tuple(f"state[{i}]" for i in range(width))
    rec.log(
        "dataset",
        rr.AnyValues(
            source=pa.array([str(episodes.source)]),
            state_features=pa.array([" + ".join(episodes.state_features)]),
            action_features=pa.array([" + ".join(episodes.action_features)]),
            state_columns=pa.array([", ".join(state_columns)]),
            action_columns=pa.array([", ".join(episodes.action_names)]),
        ),
        static=True,
    )


def _log_table(rec: rr.RecordingStream, table: pd.DataFrame, summary: str) -> None:
    labels = table["label"].astype(str).tolist() if "label" in table else [""] * len(table)
    rec.send_columns(
        "curation/scores",
        indexes=[rr.TimeColumn("rank", sequence=table["rank"].to_numpy(np.int64))],
        columns=rr.AnyValues.columns(
            episode_id=table["episode_id"].tolist(),
            score=table["score"].to_numpy(np.float64),
            kept=table["kept"].to_numpy(bool),
            label=labels,
        ),
    )
    lines = ["| rank | episode | score | kept | label |", "|---:|---|---:|:---:|---|"]
    for r, label in zip(table.itertuples(index=False), labels, strict=True):
        lines.append(f"| {r.rank} | {r.episode_id} | {r.score:.4g} | {'yes' if r.kept else 'no'} | {label} |")
    rec.log("curation/table", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True)
    rec.log("curation/summary", rr.TextDocument(summary, media_type="text/markdown"), static=True)
