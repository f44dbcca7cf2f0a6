"""The per-metric score tables of an audit, and for `metric=all` the one table that sets them side by side.

One metric: episode_id, score, rank (1 = best), kept (the top keep_fraction)
and label when labels exist (with the number behind it, JIGSAWS's `grs`); `scores.csv`
of a single-metric audit.

Every offline metric (`metric=all`): one row per episode in episode order,
columns <metric> (the score), <metric>_rank, <metric>_kept for each metric,
`n_drop` (how many metrics would drop the episode) and label; beside it the
Spearman rank correlation of every pair of metrics, so a user sees where the
metrics agree.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from study.audit.labels import EpisodeLabels
from study.data.formats import Episodes
from study.learn.curation import keep_top, rank_demos


def score_table(
    episodes: Episodes, scores: np.ndarray, keep_fraction: float, labels: EpisodeLabels | None
) -> pd.DataFrame:
    """episode_id, score, rank (1 = best), kept (the top keep_fraction), and label when labels exist."""
    table = keep_top(rank_demos(list(episodes.ids), scores), keep_fraction)
    table = table.rename(columns={"demo_id": "episode_id"})[["episode_id", "score", "rank", "kept"]]
    if labels is not None:
        table["label"] = [labels.by_id.get(i, "") for i in table["episode_id"]]
        if labels.values:  # the number behind the label (JIGSAWS's GRS), NaN where an episode has none
            table[labels.value_name] = [labels.values.get(i, np.nan) for i in table["episode_id"]]
    return table


def wide_table(episodes: Episodes, tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """One row per episode (episode order): <m>, <m>_rank, <m>_kept per metric, n_drop, label if any."""
    out = pd.DataFrame({"episode_id": list(episodes.ids)})
    for name, table in tables.items():
        by_id = table.set_index("episode_id").loc[out["episode_id"]]
        out[name] = by_id["score"].to_numpy()
        out[f"{name}_rank"] = by_id["rank"].to_numpy()
        out[f"{name}_kept"] = by_id["kept"].to_numpy()
    out["n_drop"] = sum((~out[f"{name}_kept"]).astype(int) for name in tables)
    first = next(iter(tables.values()))
    labelled = [c for c in first.columns if c not in ("episode_id", "score", "rank", "kept")]
    for column in labelled:  # label, and the number behind it where the labels have one
        out[column] = first.set_index("episode_id").loc[out["episode_id"], column].to_numpy()
    return out


def rank_correlations(wide: pd.DataFrame, metrics: list[str]) -> pd.DataFrame:
    """Spearman correlation of every pair of metrics' scores (the Pearson correlation of their ranks,
    ties averaged): NaN for a metric whose scores all tie, never a correlation of the id order that
    breaks its ties in the keep-list."""
    return wide[metrics].astype(float).rank().corr(method="pearson")


def consensus_table(wide: pd.DataFrame, metrics: list[str], labels: bool) -> pd.DataFrame:
    """The recording's ordering of `metric=all`: score = minus the mean rank, kept = kept by every metric."""
    mean_rank = wide[[f"{m}_rank" for m in metrics]].mean(axis=1).to_numpy()
    table = rank_demos(list(wide["episode_id"]), -mean_rank).rename(columns={"demo_id": "episode_id"})
    kept = dict(zip(wide["episode_id"], wide["n_drop"] == 0, strict=True))
    table["kept"] = [kept[i] for i in table["episode_id"]]
    if labels:
        label = dict(zip(wide["episode_id"], wide["label"], strict=True))
        table["label"] = [label[i] for i in table["episode_id"]]
    return table
