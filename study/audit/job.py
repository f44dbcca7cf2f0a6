"""One audit, from config values to its saved outputs; no Hydra in here.

read the dataset (states and actions by feature name, every episode checked)
-> read real labels, if any -> check the export can be written -> score the
read-only views through the metric interface (one metric, or every offline one
for `metric=all`) -> rank and keep the top fraction -> write scores.csv, the
keep-list, the format's own export, the recording, config.yaml, and audit.json last.
Everything that can reject the input runs before the first file is written.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from study.atomic import write_text
from study.audit import columns
from study.audit.config import DatasetConfig, ExportConfig, dataset_name
from study.audit.exports import check_writable, write_drop_list, write_filter_keys
from study.audit.labels import EpisodeLabels, detection, read_labels
from study.audit.table import consensus_table, rank_correlations, score_table, wide_table
from study.checks import ConfigError
from study.data.formats import Episodes, dataset_error, dataset_format, read_episodes
from study.learn.curation import n_kept
from study.metrics import confound
from study.metrics.base import Metric, checked_scores
from study.pipeline.detection import AUTO, DetectionConfig, truncated_views
from study.pipeline.layout import (
    AUDIT_RESULT,
    CONFIG,
    CURATED,
    DROP_LIST,
    KEEP_LIST,
    RANK_CORRELATIONS,
    RECORDING,
    SCORES,
)
from study.recording.audit import write_audit_recording
from study.recording.stream import RerunConfig

log = logging.getLogger(__name__)
LENGTH_KEYS = ("length_spearman", "length_confound", "length_note")  # how each metric follows length

__all__ = ["AuditSpec", "load_dataset", "run_audit", "score_table"]


@dataclass
class AuditSpec:
    """Everything an audit needs, as plain typed values."""

    dataset: DatasetConfig
    metric_name: str
    metric: Metric | None  # None for metric=all, whose metrics are `members`
    export: ExportConfig
    rerun: RerunConfig
    out_dir: Path
    threads: int = 1
    config_yaml: str = ""  # the composed config, saved beside the results
    members: dict[str, Metric] = field(default_factory=dict)  # metric=all: every offline metric, by name
    detection: DetectionConfig = field(default_factory=DetectionConfig)  # what the metrics see of lengths

    @property
    def name(self) -> str:
        return dataset_name(self.dataset.path, self.dataset.name)

    @property
    def metrics(self) -> dict[str, Metric]:
        return dict(self.members) if self.members else {self.metric_name: self.metric}

    @property
    def curated(self) -> Path:
        return Path(self.export.copy_to) if self.export.copy_to else self.out_dir / CURATED


def _signature(path: Path) -> tuple:
    """Size and modification time of the file, or of every file under the folder: what a read depends on."""
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return tuple((str(f), f.stat().st_size, f.stat().st_mtime_ns) for f in files)


@functools.lru_cache(maxsize=1)
def _read_cached(
    fmt: str,
    path: Path,
    state: tuple | None,
    action: tuple | None,
    fps: float | None,
    signature: tuple,
    options: tuple = (),
) -> Episodes:
    return read_episodes(fmt, path, state, action, fps, **dict(options))


def _names(value: Any) -> tuple | None:
    return None if value is None else (value,) if isinstance(value, str) else tuple(value)


def load_dataset(cfg: DatasetConfig) -> Episodes:
    """The dataset's episodes, with the recording's 3-D columns checked against the state width.

    The jobs of a sweep (`-m metric=a,b,c`) run in one process: the last
    dataset read is kept, and reused while none of its files has changed.
    """
    path = cfg.resolved_path
    signature = _signature(path) if path.exists() else ()
    options = tuple(sorted(cfg.reader_options.items()))
    episodes = _read_cached(
        cfg.format, path, _names(cfg.state), _names(cfg.action), cfg.fps, signature, options
    )
    width = episodes.states[0].shape[1]
    bad = [c for c in cfg.xyz_columns or [] if c >= width]
    if bad or len(cfg.xyz_columns or []) > 3:
        raise dataset_error(
            episodes.source,
            f"dataset.xyz_columns={cfg.xyz_columns} does not pick at most 3 of the {width} state columns",
            "choose up to three columns below the state width (or null for the first three)",
        )
    return episodes


def run_audit(spec: AuditSpec, episodes: Episodes) -> dict[str, Any]:
    """Audit `episodes` and write the outputs into `spec.out_dir`; returns audit.json's dict."""
    with threadpool_limits(spec.threads):
        return _run_audit(spec, episodes)


def _preflight(spec: AuditSpec, episodes: Episodes) -> None:
    """What would fail after scoring, checked before it: a read-only in-place file, one mask for many."""
    if dataset_format(episodes.format).keep_list != "filter_keys":
        return
    check_writable(episodes.source, spec.export)
    if spec.members and spec.export.robomimic != "off" and not spec.export.per_metric:
        raise ValueError(
            f"export.filter_key={spec.export.filter_key!r} names one mask, but metric=all writes one per "
            "metric: put {metric} in it (the default is audit_{metric})"
        )


def _run_audit(spec: AuditSpec, episodes: Episodes) -> dict[str, Any]:
    started = time.perf_counter()
    labels = read_labels(spec.dataset.labels, episodes)
    _preflight(spec, episodes)
    notes = [w for n, m in spec.metrics.items() for w in columns.warnings(n, m, episodes)]
    for note in notes:
        log.warning(note)
    per_metric, tables = {}, {}
    for name, metric in spec.metrics.items():
        t0 = time.perf_counter()
        scores = _scores(spec, name, metric, episodes)
        tie = _tie(name, scores, spec.dataset.keep_fraction)
        if tie and not spec.members:
            raise ValueError(f"{tie}; nothing is dropped or written: {TIE_FIX}")
        if tie:  # metric=all: the other members still rank; this one's drops are named as meaningless
            notes.append(f"{tie}: do not drop by it ({TIE_FIX})")
            log.warning(notes[-1])
        tables[name] = score_table(episodes, scores, spec.dataset.keep_fraction, labels)
        per_metric[name] = _metric_result(name, metric, episodes, tables[name], scores, labels)
        per_metric[name]["score_seconds"] = time.perf_counter() - t0

    out = spec.out_dir
    out.mkdir(parents=True, exist_ok=True)
    if spec.members:
        wide = wide_table(episodes, tables)
        correlations = rank_correlations(wide, list(tables))
        write_text(out / SCORES, wide.to_csv(index=False))
        write_text(out / RANK_CORRELATIONS, correlations.to_csv(index_label="metric"))
        shown = consensus_table(wide, list(tables), labels is not None)
    else:
        shown = tables[spec.metric_name]
        write_text(out / SCORES, shown.to_csv(index=False))
        write_text(out / KEEP_LIST, "".join(f"{i}\n" for i in per_metric[spec.metric_name]["kept"]))
    exports = _exports(spec, episodes, per_metric)
    summary = _summary(spec, episodes, per_metric, notes)
    if spec.rerun.mode != "off":
        write_audit_recording(
            out / RECORDING,
            name=f"{spec.name}_{spec.metric_name}",
            episodes=episodes,
            table=shown,
            xyz_columns=spec.dataset.xyz_columns,
            caps=spec.rerun,
            summary=summary,
        )
    if spec.config_yaml:
        write_text(out / CONFIG, spec.config_yaml)
    result = {"dataset": _dataset_block(spec, episodes), "metric": spec.metric_name}
    if spec.members:
        result |= _table_result(per_metric, correlations, wide)
    else:
        one = per_metric[spec.metric_name]
        single = ("metric_params", "reads", "n_kept", "n_dropped", "detection", *LENGTH_KEYS)
        result |= {k: one[k] for k in single}
        result["score_seconds"] = one["score_seconds"]
    result |= {
        "keep_fraction": spec.dataset.keep_fraction,
        "truncate_t": audit_window(spec.detection),
        "warnings": notes,
        "exports": exports,
        "total_seconds": time.perf_counter() - started,
    }
    write_text(out / AUDIT_RESULT, json.dumps(result, indent=2))
    return result


TIE_FIX = (
    "check that the metric reads columns that vary (dataset.state, dataset.action), or choose another metric"
)


def _tie(name: str, scores: np.ndarray, keep_fraction: float) -> str | None:
    """Scores that are all equal rank nothing: dropping by them would drop by episode order."""
    n = len(scores)
    if n < 2 or keep_fraction >= 1.0 or not np.all(scores == scores[0]):
        return None
    return (
        f"{name} ranks nothing: all {n} episodes tie at score {float(scores[0]):g}, so the ranking would "
        f"drop {n - n_kept(keep_fraction, n)} of them by episode order, not by quality"
    )


def audit_window(config: DetectionConfig) -> int | None:
    """The steps an audit's metrics see: a recorded dataset carries no success test, so no `auto`."""
    if config.window == AUTO:
        raise ConfigError(
            f"detection.truncate_t={AUTO} needs each episode's success test, which a recorded dataset "
            "does not carry: give the steps, detection.truncate_t=<the shortest good episode's length>"
        )
    return config.window  # type: ignore[return-value]  # an int or None here


def _scores(spec: AuditSpec, name: str, metric: Metric, episodes: Episodes) -> np.ndarray:
    """One metric's scores; under metric=all an error names the member and where its options live."""
    try:
        views = truncated_views(episodes.views(), audit_window(spec.detection))
        return checked_scores(metric, views, list(episodes.ids))
    except ValueError as err:
        if not spec.members:
            raise
        raise ValueError(
            f"metric=all, member {name}: {err} (its options are set as metric.members.{name}.<option>)"
        ) from err


def _metric_result(
    name: str,
    metric: Metric,
    episodes: Episodes,
    table: Any,
    scores: np.ndarray,
    labels: EpisodeLabels | None,
) -> dict[str, Any]:
    kept_ids = set(table.loc[table["kept"], "episode_id"])
    kept = [i for i in episodes.ids if i in kept_ids]  # episode order
    dropped = [n for n, i in zip(episodes.indices, episodes.ids, strict=True) if i not in kept_ids]
    spearman = confound.length_spearman(scores, np.array([len(s) for s in episodes.states]))
    return {
        "length_spearman": spearman.value,
        "length_confound": confound.confound_severity(spearman),
        "length_note": spearman.reason,
        "metric_params": _params(metric),
        "reads": columns.reads(metric, episodes),
        "kept": kept,
        "dropped": [i for i in episodes.ids if i not in kept_ids],
        "dropped_indices": dropped,
        "n_kept": len(kept),
        "n_dropped": len(dropped),
        "detection": detection(scores, list(episodes.ids), labels) if labels is not None else None,
    }


def _exports(spec: AuditSpec, episodes: Episodes, per_metric: dict[str, dict]) -> dict[str, Any]:
    """drop_episodes.json and the lerobot command(s), or the robomimic masks; as audit.json records them."""
    exports: dict[str, Any] = {}
    fmt = dataset_format(episodes.format)
    if fmt.keep_list == "none":
        return exports  # a format no curation tool reads (JIGSAWS): scores.csv and keep.txt are the keep-list
    if fmt.keep_list == "drop_list":
        command = fmt.edit_command
        commands = {
            m: command(episodes.source, spec.name, r["dropped_indices"])
            if r["dropped_indices"] and command
            else None
            for m, r in per_metric.items()
        }
        key = f"{fmt.name}_command"
        if spec.members:
            return {f"{key}s": commands}
        write_drop_list(spec.out_dir / DROP_LIST, per_metric[spec.metric_name]["dropped_indices"])
        return {"drop_list": str(spec.out_dir / DROP_LIST), key: commands[spec.metric_name]}
    kept = {m: r["kept"] for m, r in per_metric.items()}
    written = write_filter_keys(episodes.source, kept, spec.export, spec.curated)
    if written is None:
        return {"filter_key": None, "filter_key_file": None} if not spec.members else {"filter_keys": None}
    if spec.members:
        exports["filter_keys"] = written["keys"]
    else:
        keys = written["keys"][spec.metric_name]
        exports |= {"filter_key": keys[0], "split_keys": keys[1:]}
    exports |= {
        "filter_key_file": written["file"],
        "validation_key": written["validation_key"],
        "left_to_validation": written["left_to_validation"],
        "rebuilt_copy": written["rebuilt_copy"],  # null, or the earlier copy's masks carried or dropped
    }
    return exports


def _dataset_block(spec: AuditSpec, episodes: Episodes) -> dict[str, Any]:
    return {
        "name": spec.name,
        "format": episodes.format,
        "path": str(episodes.source),
        "n_episodes": len(episodes),
        "n_frames": episodes.n_frames,
        "fps": episodes.fps,
        "state": list(episodes.state_features),
        "action": list(episodes.action_features),
        "state_columns": list(columns.column_names(episodes)),
        "action_columns": list(episodes.action_names),
    }


def _table_result(per_metric: dict[str, dict], correlations: Any, wide: Any) -> dict[str, Any]:
    """audit.json of metric=all: per metric what a single audit records, the correlations, the drops."""
    keys = ("metric_params", "reads", "n_kept", "n_dropped", "dropped", "detection", "score_seconds")
    keys += LENGTH_KEYS
    return {
        "metrics": list(per_metric),
        "per_metric": {m: {k: r[k] for k in keys} for m, r in per_metric.items()},
        "rank_correlation": {  # null where a metric's scores all tie
            m: {n: None if np.isnan(v) else float(v) for n, v in row.items()}
            for m, row in correlations.iterrows()
        },
        "dropped_by_every_metric": list(wide.loc[wide["n_drop"] == len(per_metric), "episode_id"]),
    }


def _params(metric: Metric) -> dict[str, Any]:
    return dataclasses.asdict(metric) if dataclasses.is_dataclass(metric) else {"name": metric.name}


def _summary(spec: AuditSpec, episodes: Episodes, per_metric: dict[str, dict], notes: list[str]) -> str:
    lines = [
        f"# audit of {spec.name} ({episodes.format}) by {spec.metric_name}",
        "",
        f"- {len(episodes)} episodes, {episodes.n_frames} frames",
        f"- state {' + '.join(episodes.state_features)} ({len(columns.column_names(episodes))} columns), "
        f"action {' + '.join(episodes.action_features)} ({len(episodes.action_names)} columns)",
    ]
    for name, r in per_metric.items():
        lines.append(
            f"- {name}: kept {r['n_kept']} ({spec.dataset.keep_fraction:.0%}), dropped {r['n_dropped']}"
            + (
                ""
                if r["reads"] is None
                else f"; reads state columns {r['reads']['ee_columns']} as the end effector"
            )
        )
        if r["detection"] is not None:
            d = r["detection"]
            lines.append(
                f"  detection AUROC {d['auroc']:.3f} against {d['n_labelled']} labelled episodes "
                f"(good = {', '.join(d['positive'])})"
            )
    lines += [f"- warning: {n}" for n in notes]
    ordering = "the mean rank over the metrics" if spec.members else "score"
    lines += ["", f"Colours: episodes from red (lowest {ordering}) through amber to green (highest)."]
    return "\n".join(lines)
