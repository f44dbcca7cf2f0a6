"""Real quality labels of a dataset's episodes, and the detection AUROC of the scores against them.

Labels come from robomimic filter keys (the multi-human datasets list their
operators' demos under `better`, `okay` and `worse`) or from a CSV with
columns `episode_id` and `label`. An episode id in the CSV is the format's id
(LeRobot's episode_index, robomimic's demo_N) or the episode's integer index.
A JIGSAWS root (`source=jigsaws`, `dataset.format=jigsaws`) labels its trials in
the task's meta file: `target=skill` gives the self-reported skill code (E, I,
N; good = E unless `positive` is set), `target=grs` the Global Rating Score cut
at the task's tertiles (worse = at or below the 1/3 quantile of its labelled
trials, better = above the 2/3 quantile, okay between) or at `grs_threshold`;
either way the GRS is kept as a number (`values`) for rank statistics.
`positive` names the labels of good demos; every other label counts as bad,
and episodes without a label are left out of the AUROC.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from study.audit.config import LabelsConfig
from study.data.formats import Episodes, dataset_error, dataset_format, filter_keys
from study.data.formats.jigsaws import read_trials
from study.metrics.detection import auroc


@dataclass(frozen=True)
class EpisodeLabels:
    by_id: dict[str, str]  # episode id -> label
    positive: frozenset[str]
    source: str  # where they were read, for the report
    values: dict[str, float] = field(default_factory=dict)  # episode id -> a number behind the label (GRS)
    value_name: str = "value"  # its column in scores.csv


def read_labels(cfg: LabelsConfig, episodes: Episodes) -> EpisodeLabels | None:
    """The labels `cfg` asks for, checked against the episodes; None for source=none."""
    if cfg.source == "none":
        return None
    if cfg.source == "filter_keys":
        if not dataset_format(episodes.format).masks:
            raise dataset_error(
                episodes.source,
                f"dataset.labels.source=filter_keys needs a robomimic file ({episodes.format} has no "
                "filter keys)",
                "give the labels as a CSV: dataset.labels.source=csv dataset.labels.csv=<path>",
            )
        by_id, source = (
            _from_filter_keys(episodes, cfg.keys),
            f"{episodes.source} mask/{{{','.join(cfg.keys)}}}",
        )
    elif cfg.source == "jigsaws":
        return _checked(_from_jigsaws(cfg, episodes))
    else:
        path = Path(str(cfg.csv)).expanduser().resolve()
        by_id, source = _from_csv(path, episodes), str(path)
    return _checked(EpisodeLabels(by_id, cfg.good, source))


def _checked(labels: EpisodeLabels) -> EpisodeLabels:
    """The labels, if they hold good and bad demos (an AUROC needs both)."""
    by_id, source = labels.by_id, labels.source
    good = sum(v in labels.positive for v in by_id.values())
    if good == 0 or good == len(by_id):
        found = ", ".join(sorted(set(by_id.values())))
        raise dataset_error(
            source,
            f"an AUROC needs good and bad demos, but positive={sorted(labels.positive)} marks {good} "
            f"of the {len(by_id)} labelled episodes good (labels found: {found})",
            "set dataset.labels.positive to the labels of good demos",
        )
    return labels


def _from_jigsaws(cfg: LabelsConfig, episodes: Episodes) -> EpisodeLabels:
    """The meta file's skill codes or GRS classes of the trials read, the GRS kept as a number."""
    if episodes.format != "jigsaws":
        raise dataset_error(
            episodes.source,
            "dataset.labels.source=jigsaws reads a JIGSAWS meta file, which this dataset does not have",
            "use it with dataset.format=jigsaws, or give the labels as a CSV (dataset.labels.source=csv)",
        )
    task = episodes.ids[0].rsplit("_", 1)[0]  # the reader names each episode <Task>_<surgeon><trial>
    trials = {n: t for n, t in read_trials(episodes.source, task).items() if n in set(episodes.ids)}
    grs = {n: t.grs for n, t in trials.items()}
    if cfg.target == "skill":
        by_id = {n: t.skill for n, t in trials.items()}
    else:
        by_id = grs_classes(grs, cfg.grs_threshold)
    source = f"{episodes.source} meta_file_{task} ({cfg.target})"
    return EpisodeLabels(by_id, cfg.good, source, values=grs, value_name="grs")


def grs_classes(grs: dict[str, float], threshold: float | None = None) -> dict[str, str]:
    """worse / okay / better by the tertiles of the GRS given (at or below the 1/3 quantile: worse; above the
    2/3 quantile: better), or worse / better at `threshold` (above it: better)."""
    values = np.array(list(grs.values()), dtype=np.float64)
    low, high = (threshold, threshold) if threshold is not None else np.quantile(values, [1 / 3, 2 / 3])
    return {n: "worse" if g <= low else "better" if g > high else "okay" for n, g in grs.items()}


def _from_filter_keys(episodes: Episodes, keys: Sequence[str]) -> dict[str, str]:
    masks = filter_keys(episodes.source)
    missing = [k for k in keys if k not in masks]
    if missing:
        raise dataset_error(
            episodes.source,
            f"no filter key mask/{missing[0]} (the file has: {', '.join(sorted(masks)) or 'none'})",
            "list the label filter keys with dataset.labels.keys=[...]",
        )
    empty = [k for k in keys if not masks[k]]
    if empty:
        raise dataset_error(
            episodes.source,
            f"mask/{empty[0]} lists no demos, so it labels nothing",
            "list the label filter keys that hold demos with dataset.labels.keys=[...] "
            f"(non-empty keys: {', '.join(sorted(k for k, v in masks.items() if v)) or 'none'})",
        )
    known, out = set(episodes.ids), {}
    for key in keys:
        for demo in masks[key]:
            if demo not in known:
                raise dataset_error(
                    episodes.source, f"mask/{key} lists a demo the file lacks", "fix the mask", demo
                )
            if demo in out:
                raise dataset_error(
                    episodes.source,
                    f"listed under both mask/{out[demo]} and mask/{key}",
                    "choose label keys that do not overlap (dataset.labels.keys)",
                    demo,
                )
            out[demo] = key
    return out


def _from_csv(path: Path, episodes: Episodes) -> dict[str, str]:
    if not path.is_file():
        raise dataset_error(path, "missing file", "point dataset.labels.csv at a CSV of episode_id,label")
    table = pd.read_csv(path, dtype=str, keep_default_na=False)
    missing = [c for c in ("episode_id", "label") if c not in table.columns]
    if missing:
        raise dataset_error(
            path, f"missing column(s) {', '.join(missing)}", "give columns episode_id and label"
        )
    lookup = {i: i for i in episodes.ids} | {
        str(n): i for n, i in zip(episodes.indices, episodes.ids, strict=True)
    }
    out: dict[str, str] = {}
    for row, (raw, label) in enumerate(zip(table["episode_id"], table["label"], strict=True), start=2):
        episode = lookup.get(raw.strip())
        if episode is None:
            raise dataset_error(path, f"line {row}: the dataset has no episode {raw!r}", "fix the episode id")
        if episode in out:
            raise dataset_error(path, f"line {row}: a second label for this episode", "keep one", episode)
        out[episode] = label.strip()
    return out


def detection(scores: np.ndarray, ids: Sequence[str], labels: EpisodeLabels) -> dict[str, object]:
    """AUROC of good (positive) against bad labelled episodes, and of good against each bad label."""
    index = {i: n for n, i in enumerate(ids)}
    labelled = [i for i in ids if i in labels.by_id]
    values = np.array([labels.by_id[i] for i in labelled], dtype=object)
    picked = np.asarray(scores, dtype=np.float64)[[index[i] for i in labelled]]
    good = np.isin(values, list(labels.positive))
    by_label = {
        name: auroc(picked[good | (values == name)], good[good | (values == name)])
        for name in sorted(set(values[~good].tolist()))
    }
    return {
        "source": labels.source,
        "positive": sorted(labels.positive),
        "n_labelled": len(labelled),
        "n_positive": int(good.sum()),
        "counts": {str(k): int(v) for k, v in zip(*np.unique(values, return_counts=True), strict=True)},
        "auroc": auroc(picked, good),
        "auroc_by_label": by_label,
    }
