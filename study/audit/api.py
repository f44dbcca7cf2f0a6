"""The audit as Python calls: `from study import audit; frame = audit.score(path, metrics=["knn"])`.

No second pipeline: `score` composes `conf/audit.yaml` as `python -m study.audit` does and runs
the CLI's own `study.audit.app.audit` (metric=all with the chosen members), so the frame is the
CLI's scores.csv of that audit. `write_keep_lists` hands a keep column to the same export code
an audit runs (`study.audit.job`), so its files are the CLI's.

The frame carries what later calls need in `frame.attrs["audit"]`: the dataset's config and
audit.json's dict. pandas keeps `.attrs` through `copy`, `assign` and column edits.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
from hydra import compose
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, ValidationError

from study.atomic import write_text
from study.audit import app
from study.audit.config import ALL, OFFLINE_METRICS, DatasetConfig, ExportConfig
from study.audit.job import AuditSpec, _exports, load_dataset
from study.learn.curation import keep_top, rank_demos
from study.pipeline.config import hydra_session
from study.pipeline.layout import AUDIT_RESULT, CONFIG, SCORES
from study.recording import RerunConfig

ATTRS = "audit"  # the key of frame.attrs that holds the audit behind a frame
KEEP_PREFIX = "keep_"  # audit.keep's column: keep_<metric>; the score-time one is <metric>_kept

__all__ = ["keep", "score", "write_keep_lists", "write_report"]


def score(
    path: str | Path,
    format: str = "lerobot",  # noqa: A002  (the CLI's dataset.format)
    metrics: Sequence[str] = ("knn",),
    state: str | Sequence[str] | None = None,
    action: str | Sequence[str] | None = None,
    **options: Any,
) -> pd.DataFrame:
    """One row per episode (episode order): episode_id, <metric>, <metric>_rank, <metric>_kept per
    metric, n_drop, and label (with its number, if any) when `labels={"source": ...}` is given.

    `state` / `action` are the CLI's dataset.state / dataset.action; `options` its other dataset.*
    keys (keep_fraction=0.8, fps=30, labels={...}, ...). Writes nothing: keep-lists and the report
    are `write_keep_lists` and `write_report`.
    """
    names = _metric_names(metrics)
    cfg = _config(path, format, names, {"state": state, "action": action, **options})
    with tempfile.TemporaryDirectory(prefix="demo-audit-") as tmp:
        result = app.audit(cfg, Path(tmp))
        frame = _read_scores(Path(tmp) / SCORES)
    ordered = ["episode_id", *(f"{m}{end}" for m in names for end in ("", "_rank", "_kept"))]
    frame = frame[ordered + [c for c in frame.columns if c not in ordered]]  # the metrics as asked
    frame.attrs[ATTRS] = {"dataset": OmegaConf.to_object(cfg.dataset), "result": result, "metrics": names}
    return frame


def keep(frame: pd.DataFrame, fraction: float = 0.8, by: str | None = None) -> pd.DataFrame:
    """The frame with keep_<by>: the best `fraction` of episodes by <by>'s score, ties broken by
    episode id as the audit breaks them (fraction = the audit's keep_fraction gives <by>_kept)."""
    by = _metric_of(frame, by)
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"audit.keep: fraction={fraction} is outside (0, 1]: the share of episodes to keep")
    ids = [str(i) for i in frame["episode_id"]]
    ranked = keep_top(rank_demos(ids, frame[by].to_numpy(dtype=float)), fraction)
    kept = dict(zip(ranked["demo_id"], ranked["kept"], strict=True))
    return frame.assign(**{f"{KEEP_PREFIX}{by}": [bool(kept[i]) for i in ids]})


def write_keep_lists(
    frame: pd.DataFrame,
    out: str | Path,
    by: str | None = None,
    column: str | None = None,
    robomimic: str = "copy",
    filter_key: str = "audit_{metric}",
    copy_to: str | Path | None = None,
) -> dict[str, Any]:
    """The keep-list of `column` (keep_<by> if `keep` made one, else <by>_kept) in the form the CLI
    writes into `out`: LeRobot drop_episodes.json and its lerobot-edit-dataset command; robomimic
    the filter-key masks (export.robomimic / export.filter_key / export.copy_to as `robomimic`,
    `filter_key`, `copy_to`). Returns what audit.json records under "exports"."""
    by = _metric_of(frame, by)
    column = column or (f"{KEEP_PREFIX}{by}" if f"{KEEP_PREFIX}{by}" in frame else f"{by}_kept")
    if column not in frame:
        raise ValueError(
            f"audit.write_keep_lists: the frame has no column {column!r}; its columns are "
            f"{', '.join(map(str, frame.columns))}"
        )
    dataset = _audit_of(frame)["dataset"]
    episodes = load_dataset(dataset)  # the audit's read, kept while the files are unchanged
    kept_ids = {str(i) for i, k in zip(frame["episode_id"], frame[column], strict=True) if bool(k)}
    kept = [i for i in episodes.ids if i in kept_ids]
    dropped = [n for n, i in zip(episodes.indices, episodes.ids, strict=True) if i not in kept_ids]
    export = ExportConfig(robomimic=robomimic, filter_key=filter_key, copy_to=_str(copy_to))
    spec = AuditSpec(dataset, by, None, export, RerunConfig(mode="off"), Path(out))
    Path(out).mkdir(parents=True, exist_ok=True)
    # the audit's own export step, as one metric's audit runs it
    return _exports(spec, episodes, {by: {"kept": kept, "dropped_indices": dropped}})


def write_report(frame: pd.DataFrame, out: str | Path) -> Path:
    """report.html of the frame's audit in `out`, beside the scores.csv and audit.json it is read from
    (the CLI's report, `study.audit.page`); its keep-lists are the score-time <metric>_kept."""
    from study.audit.page import write_report as write_page  # the kernel's machinery: loaded when asked

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    columns = [c for c in frame.columns if not str(c).startswith(KEEP_PREFIX)]
    write_text(folder / SCORES, frame[columns].to_csv(index=False))
    write_text(folder / AUDIT_RESULT, json.dumps(_audit_of(frame)["result"], indent=2))
    dataset = OmegaConf.structured(_audit_of(frame)["dataset"])
    write_text(folder / CONFIG, OmegaConf.to_yaml({"dataset": dataset}))  # how the report reads it again
    return write_page(folder)


def _metric_names(metrics: Sequence[str] | str) -> list[str]:
    names = [metrics] if isinstance(metrics, str) else list(metrics)
    unknown = [n for n in names if n not in OFFLINE_METRICS]
    if not names or unknown:
        raise ValueError(
            f"audit.score: metrics={names} — {', '.join(unknown) or 'none given'}: choose from "
            f"{', '.join(OFFLINE_METRICS)}"
        )
    return list(dict.fromkeys(names))


def _config(path: str | Path, fmt: str, names: list[str], dataset: Mapping[str, Any]) -> DictConfig:
    """conf/audit.yaml as the CLI composes it with metric=all, only `names` among its members, no
    recording and no export (write_keep_lists writes those), and `dataset` merged into dataset.*."""
    app.register()
    with hydra_session():
        cfg = compose("audit", overrides=[f"metric={ALL}", "rerun=off", "export.robomimic=off"])
    for name in OFFLINE_METRICS:
        if name not in names:
            cfg.metric.members[name] = None  # a member set to null is left out (app.build_members)
    cfg.dataset.format = fmt
    cfg.dataset.path = str(path)
    for key, value in dataset.items():
        if value is None and key in ("state", "action"):
            continue
        try:
            OmegaConf.update(cfg, f"dataset.{key}", value, merge=True)
        except (ConfigAttributeError, ConfigKeyError, ValidationError) as err:
            known = ", ".join(f for f in DatasetConfig.__dataclass_fields__ if f not in ("format", "path"))
            reason = str(err).splitlines()[0]
            raise ValueError(
                f"audit.score: {key}={value!r} is not a dataset option ({reason}); the options are "
                f"the CLI's dataset.* keys: {known}"
            ) from None
    return cfg


def _read_scores(path: Path) -> pd.DataFrame:
    """scores.csv as the CLI wrote it, ids and labels as text (pandas reads its floats back exactly)."""
    frame = pd.read_csv(path, dtype={"episode_id": str, "label": str})
    if "label" in frame:
        frame["label"] = frame["label"].fillna("")  # an unlabelled episode: '' as the audit has it
    return frame


def _audit_of(frame: pd.DataFrame) -> dict[str, Any]:
    if ATTRS not in frame.attrs:
        raise ValueError(
            "the frame carries no audit (frame.attrs['audit']): pass the frame audit.score returned, "
            "or one made from it with copy/assign (pandas keeps .attrs through those)"
        )
    return frame.attrs[ATTRS]


def _metric_of(frame: pd.DataFrame, by: str | None) -> str:
    """`by`, or the audit's only metric; a metric the frame has no scores of is named with those it has."""
    metrics = _audit_of(frame)["metrics"]
    if by is None and len(metrics) == 1:
        return metrics[0]
    if by not in metrics:
        raise ValueError(f"by={by!r}: the frame holds the scores of {', '.join(metrics)}; choose one")
    return str(by)


def _str(path: str | Path | None) -> str | None:
    return None if path is None else str(path)
