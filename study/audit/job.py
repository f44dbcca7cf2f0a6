"""One audit, from config values to its saved outputs; no Hydra in here.

read the dataset (states and actions by feature name, every episode checked)
-> read real labels, if any -> score the read-only views through the metric
interface -> rank and keep the top fraction -> write scores.csv, the keep-list,
the format's own export, the recording, config.yaml, and audit.json last.
Everything that can reject the input runs before the first file is written.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
from threadpoolctl import threadpool_limits

from study.atomic import write_text
from study.audit.config import DatasetConfig, ExportConfig, dataset_name
from study.audit.exports import lerobot_command, write_drop_list, write_filter_key
from study.audit.labels import EpisodeLabels, detection, read_labels
from study.data.formats import Episodes, dataset_error, read_episodes
from study.learn.curation import keep_top, rank_demos
from study.metrics.base import Metric, checked_scores
from study.pipeline.layout import AUDIT_RESULT, CONFIG, CURATED, DROP_LIST, KEEP_LIST, RECORDING, SCORES
from study.recording.audit import write_audit_recording
from study.recording.stream import RerunConfig

log = logging.getLogger(__name__)


@dataclass
class AuditSpec:
    """Everything an audit needs, as plain typed values."""

    dataset: DatasetConfig
    metric_name: str
    metric: Metric
    export: ExportConfig
    rerun: RerunConfig
    out_dir: Path
    threads: int = 1
    config_yaml: str = ""  # the composed config, saved beside the results

    @property
    def name(self) -> str:
        return dataset_name(self.dataset.path, self.dataset.name)


def _signature(path: Path) -> tuple:
    """Size and modification time of the file, or of every file under the folder: what a read depends on."""
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return tuple((str(f), f.stat().st_size, f.stat().st_mtime_ns) for f in files)


@functools.lru_cache(maxsize=1)
def _read_cached(
    fmt: str, path: Path, state: tuple | None, action: tuple | None, signature: tuple
) -> Episodes:
    return read_episodes(fmt, path, state, action)


def _names(value: Any) -> tuple | None:
    return None if value is None else (value,) if isinstance(value, str) else tuple(value)


def load_dataset(cfg: DatasetConfig) -> Episodes:
    """The dataset's episodes, with the recording's 3-D columns checked against the state width.

    The jobs of a sweep (`-m metric=a,b,c`) run in one process: the last
    dataset read is kept, and reused while none of its files has changed.
    """
    path = cfg.resolved_path
    signature = _signature(path) if path.exists() else ()
    episodes = _read_cached(cfg.format, path, _names(cfg.state), _names(cfg.action), signature)
    width = episodes.states[0].shape[1]
    bad = [c for c in cfg.xyz_columns or [] if c >= width]
    if bad or len(cfg.xyz_columns or []) > 3:
        raise dataset_error(
            episodes.source,
            f"dataset.xyz_columns={cfg.xyz_columns} does not pick at most 3 of the {width} state columns",
            "choose up to three columns below the state width (or null for the first three)",
        )
    return episodes


def score_table(
    episodes: Episodes, scores: Any, keep_fraction: float, labels: EpisodeLabels | None
) -> pd.DataFrame:
    """episode_id, score, rank (1 = best), kept (the top keep_fraction), and label when labels exist."""
    table = keep_top(rank_demos(list(episodes.ids), scores), keep_fraction)
    table = table.rename(columns={"demo_id": "episode_id"})[["episode_id", "score", "rank", "kept"]]
    if labels is not None:
        table["label"] = [labels.by_id.get(i, "") for i in table["episode_id"]]
    return table


def run_audit(spec: AuditSpec, episodes: Episodes) -> dict[str, Any]:
    """Audit `episodes` and write the outputs into `spec.out_dir`; returns audit.json's dict."""
    with threadpool_limits(spec.threads):
        return _run_audit(spec, episodes)


def _run_audit(spec: AuditSpec, episodes: Episodes) -> dict[str, Any]:
    started = time.perf_counter()
    labels = read_labels(spec.dataset.labels, episodes)
    t0 = time.perf_counter()
    scores = checked_scores(spec.metric, episodes.views(), list(episodes.ids))
    score_seconds = time.perf_counter() - t0
    table = score_table(episodes, scores, spec.dataset.keep_fraction, labels)
    kept_ids = set(table.loc[table["kept"], "episode_id"])
    kept = [i for i in episodes.ids if i in kept_ids]  # episode order
    dropped = [n for n, i in zip(episodes.indices, episodes.ids, strict=True) if i not in kept_ids]
    detect = detection(scores, list(episodes.ids), labels) if labels is not None else None

    out = spec.out_dir
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / SCORES, table.to_csv(index=False))
    write_text(out / KEEP_LIST, "".join(f"{i}\n" for i in kept))
    exports: dict[str, Any] = {}
    if episodes.format == "lerobot":
        write_drop_list(out / DROP_LIST, dropped)
        exports["drop_list"] = str(out / DROP_LIST)
        exports["lerobot_command"] = lerobot_command(episodes.source, spec.name, dropped) if dropped else None
    else:
        target = write_filter_key(episodes.source, kept, spec.export, out / CURATED)
        exports["filter_key"] = None if target is None else f"mask/{spec.export.filter_key}"
        exports["filter_key_file"] = None if target is None else str(target)
    summary = _summary(spec, episodes, len(kept), detect)
    if spec.rerun.mode != "off":
        write_audit_recording(
            out / RECORDING,
            name=f"{spec.name}_{spec.metric_name}",
            episodes=episodes,
            table=table,
            xyz_columns=spec.dataset.xyz_columns,
            caps=spec.rerun,
            summary=summary,
        )
    if spec.config_yaml:
        write_text(out / CONFIG, spec.config_yaml)
    result = {
        "dataset": {
            "name": spec.name,
            "format": episodes.format,
            "path": str(episodes.source),
            "n_episodes": len(episodes),
            "n_frames": episodes.n_frames,
            "fps": episodes.fps,
            "state": list(episodes.state_features),
            "action": list(episodes.action_features),
        },
        "metric": spec.metric_name,
        "metric_params": _params(spec.metric),
        "keep_fraction": spec.dataset.keep_fraction,
        "n_kept": len(kept),
        "n_dropped": len(dropped),
        "detection": detect,
        "exports": exports,
        "score_seconds": score_seconds,
        "total_seconds": time.perf_counter() - started,
    }
    write_text(out / AUDIT_RESULT, json.dumps(result, indent=2))
    return result


def _params(metric: Metric) -> dict[str, Any]:
    return dataclasses.asdict(metric) if dataclasses.is_dataclass(metric) else {"name": metric.name}


def _summary(spec: AuditSpec, episodes: Episodes, n_kept: int, detect: dict[str, Any] | None) -> str:
    lines = [
        f"# audit of {spec.name} ({episodes.format}) by {spec.metric_name}",
        "",
        f"- {len(episodes)} episodes, {episodes.n_frames} frames",
        f"- state {' + '.join(episodes.state_features)}, action {' + '.join(episodes.action_features)}",
        f"- kept {n_kept} ({spec.dataset.keep_fraction:.0%}), dropped {len(episodes) - n_kept}",
    ]
    if detect is not None:
        lines.append(
            f"- detection AUROC {detect['auroc']:.3f} against {detect['n_labelled']} labelled episodes "
            f"(good = {', '.join(detect['positive'])})"
        )
    lines += ["", "Colours: episodes from red (lowest score) through amber to green (highest score)."]
    return "\n".join(lines)
