"""Structured-config schema of an audit (`conf/audit.yaml`), registered in Hydra's ConfigStore.

The dataclasses are plain values with range checks in `__post_init__`; only
`register` touches Hydra. `dataset.state` / `dataset.action` take one feature
name or a list (concatenated in that order); null means the format's default.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf

from study.checks import require, require_int
from study.data.formats import dataset_format
from study.metrics import OFFLINE_METRICS
from study.pipeline import layout
from study.pipeline.config import PathsConfig, project_path
from study.pipeline.config import register as register_study
from study.pipeline.detection import DetectionConfig
from study.recording.stream import RerunConfig

LABEL_SOURCES = ("none", "filter_keys", "csv", "jigsaws")
JIGSAWS_TARGETS = ("skill", "grs")  # source=jigsaws: the self-reported skill code, or the expert-rated GRS
EXPORT_MODES = ("copy", "in_place", "off")
REPORT_MODES = ("on", "off")  # report.html beside the audit (study.audit.page)
ALL = "all"  # metric=all: every offline metric in one audit


@dataclass
class LabelsConfig:
    """Where real quality labels come from, and which of them mean a good demo."""

    source: str = "none"  # none | filter_keys | csv | jigsaws (the meta file of dataset.format=jigsaws)
    keys: list[str] = field(
        default_factory=lambda: ["better", "okay", "worse"]
    )  # filter keys that are labels
    csv: str | None = None  # a CSV with columns episode_id, label
    # labels of good demos; null: [better, clean], or [E] (expert) under source=jigsaws target=skill
    positive: list[str] | None = None
    target: str = "skill"  # source=jigsaws: skill (E/I/N) | grs (tertiles: worse, okay, better)
    grs_threshold: float | None = (
        None  # target=grs: better = GRS above it, worse = at or below; null: tertiles
    )

    def __post_init__(self) -> None:
        require(self.source in LABEL_SOURCES, "dataset.labels.source", self.source, " | ".join(LABEL_SOURCES))
        require(self.source != "csv" or bool(self.csv), "dataset.labels.csv", self.csv, "a CSV path")
        require(
            self.source != "filter_keys" or bool(self.keys), "dataset.labels.keys", self.keys, "filter keys"
        )
        require(
            self.positive is None or bool(self.positive),
            "dataset.labels.positive",
            self.positive,
            "at least one label or null",
        )
        require(
            self.target in JIGSAWS_TARGETS, "dataset.labels.target", self.target, " | ".join(JIGSAWS_TARGETS)
        )

    @property
    def good(self) -> frozenset[str]:
        """The labels of good demos: `positive`, or the source's default."""
        if self.positive is not None:
            return frozenset(self.positive)
        return frozenset(["E"] if (self.source, self.target) == ("jigsaws", "skill") else ["better", "clean"])


@dataclass
class DatasetConfig:
    """The dataset to audit and how to read it."""

    format: str = "lerobot"  # a registered format: lerobot | robomimic | jigsaws | <module>:<attribute>
    path: str = MISSING  # relative paths are taken from the working directory
    name: str | None = None  # output folder name; null: the file or folder name without suffix
    state: Any = None  # feature name(s); null: observation.state | every low-dim obs/<key>
    action: Any = None  # feature name(s); null: action | actions
    fps: float | None = None  # null: the dataset's own (LeRobot info.json fps, robomimic control_freq)
    keep_fraction: float = 0.8
    xyz_columns: list[int] | None = None  # state columns drawn as the 3-D path; null: the first three
    labels: LabelsConfig = field(default_factory=LabelsConfig)
    jigsaws_task: str | None = None  # format=jigsaws: Suturing | Knot_Tying | Needle_Passing
    jigsaws_missing: str | None = (
        None  # format=jigsaws: error (null) | skip a labelled trial without kinematics
    )

    def __post_init__(self) -> None:
        dataset_format(self.format)  # a known format, or one a <module>:<attribute> path registers
        own = {"jigsaws_task": self.jigsaws_task, "jigsaws_missing": self.jigsaws_missing}
        for key, value in own.items():
            require(
                value is None or self.format == "jigsaws",
                f"dataset.{key}",
                value,
                "null unless dataset.format=jigsaws",
            )
        require(bool(str(self.path).strip()), "dataset.path", self.path, "a dataset folder or file, not ''")
        require(0.0 < self.keep_fraction <= 1.0, "dataset.keep_fraction", self.keep_fraction, "(0, 1]")
        require(self.fps is None or self.fps > 0, "dataset.fps", self.fps, "> 0 or null")
        for column in self.xyz_columns or []:
            require_int("dataset.xyz_columns", column, 0)

    @property
    def resolved_path(self) -> Path:
        return Path(self.path).expanduser().resolve()

    @property
    def reader_options(self) -> dict[str, str]:
        """The format's own reader options that are set (JIGSAWS: task, missing)."""
        options = {"task": self.jigsaws_task, "missing": self.jigsaws_missing}
        return {k: v for k, v in options.items() if v is not None}


@dataclass
class ExportConfig:
    """The keep-list in the form the dataset's own tools take."""

    robomimic: str = "copy"  # copy | in_place | off: where mask/<filter_key> is written
    filter_key: str = "audit_{metric}"  # the mask's name; {metric} stands for the metric's name
    copy_to: str | None = None  # the curated copy (robomimic=copy); null: curated.hdf5 in the job folder

    def __post_init__(self) -> None:
        require(self.robomimic in EXPORT_MODES, "export.robomimic", self.robomimic, " | ".join(EXPORT_MODES))
        require(
            bool(self.filter_key) and "/" not in self.filter_key and self._formats(),
            "export.filter_key",
            self.filter_key,
            "a name without '/', with {metric} where the metric's name goes",
        )

    def _formats(self) -> bool:
        try:
            self.filter_key.format(metric="m")
        except (KeyError, IndexError, ValueError):
            return False
        return True

    def mask_name(self, metric: str) -> str:
        return self.filter_key.format(metric=metric)

    @property
    def per_metric(self) -> bool:
        """Whether the name differs by metric, as metric=all's one mask per metric needs."""
        return self.mask_name("a") != self.mask_name("b")


@dataclass
class FramePeriod:
    dt: float = MISSING  # the metric group reads a sample rate as 1 / sim.dt


@dataclass
class AuditConfig:
    seed: int = 42
    threads: int = 1
    paths: PathsConfig = field(default_factory=PathsConfig)
    dataset: DatasetConfig = field(default_factory=DatasetConfig)
    metric: Any = MISSING
    sim: FramePeriod = field(default_factory=FramePeriod)
    export: ExportConfig = field(default_factory=ExportConfig)
    rerun: RerunConfig = field(default_factory=RerunConfig)
    detection: DetectionConfig = field(default_factory=DetectionConfig)  # what the metrics see of lengths
    report: str = "on"  # on | off: report.html beside the results

    def __post_init__(self) -> None:
        require(self.report in REPORT_MODES, "report", self.report, " | ".join(REPORT_MODES))
        require_int("seed", self.seed, 0)
        require_int("threads", self.threads, 1)


def dataset_name(path: str, name: str | None) -> str:
    """The dataset's readable name: `name`, or its folder name, or its file name without suffix."""
    if name:
        return str(name)
    if not path:
        return "missing-dataset-path"
    resolved = Path(str(path)).expanduser().resolve()
    return resolved.name if resolved.is_dir() else resolved.stem  # a folder's dots are part of its name


# The dataset options that change what an audit reads, so that shape its scores and its curated copy.
CONTENT_KEYS = ("format", "state", "action", "jigsaws_task", "jigsaws_missing")
HASH_LENGTH = 6


def dataset_folder(outputs: Path, dataset: Mapping[str, Any]) -> str:
    """The audit folder's name: `dataset.name` if the user chose one, else the readable name and a short
    hash of the resolved path and the options that shape what is read (`low_dim-3fa9c1`), so two files
    that share a name never share a folder or a curated copy. A folder of the readable name alone
    (written before the hash) is still this dataset's if one of its audit.json records this very path."""
    path, name = str(dataset.get("path") or ""), dataset.get("name")
    readable = dataset_name(path, name)
    if name or not path:
        return readable
    resolved = str(Path(path).expanduser().resolve())
    if _audited_here(Path(outputs) / layout.AUDIT / readable, resolved):
        return readable
    return f"{readable}-{content_hash(resolved, dataset)}"


def content_hash(resolved: str, dataset: Mapping[str, Any]) -> str:
    options = {k: dataset.get(k) for k in CONTENT_KEYS}
    labels = dataset.get("labels") or {}
    if labels.get("source") == "jigsaws":  # which JIGSAWS label is the target shapes the labels read
        options["labels.target"] = labels.get("target")
    text = json.dumps([resolved, options], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:HASH_LENGTH]


def _audited_here(folder: Path, resolved: str) -> bool:
    """Whether an old-style folder holds an audit (one metric's or metric=all's) of the file at `resolved`."""
    for result in sorted(folder.glob(f"*/{layout.AUDIT_RESULT}")) if folder.is_dir() else []:
        try:
            recorded = json.loads(result.read_text())["dataset"]["path"]
        except (OSError, ValueError, KeyError, TypeError):
            continue  # unreadable or foreign: not evidence that the folder is this dataset's
        if str(recorded) == resolved:
            return True
    return False


def _dataset_folder(*, _root_: DictConfig) -> str:
    """Resolver: `dataset_folder` of the composed config (dataset.path may still be missing)."""
    outputs = Path(project_path(str(_root_.paths.outputs)))
    dataset = _root_.dataset
    values = {k: OmegaConf.select(dataset, k, default=None, throw_on_missing=False) for k in dataset}
    plain = (DictConfig, ListConfig)
    values = {k: OmegaConf.to_container(v) if isinstance(v, plain) else v for k, v in values.items()}
    return dataset_folder(outputs, values)


def register() -> None:
    """The schema, `metric=all`, and the study's resolvers (project_path, reciprocal) plus dataset_folder.

    `metric=all` composes each offline metric's own config (conf/metric/<name>.yaml) under
    metric.members.<name>, so `metric.members.knn.k=3` sets one of them.
    """
    register_study()
    store = ConfigStore.instance()
    store.store(name="audit_schema", node=AuditConfig)
    members = [f"{name}@members.{name}" for name in OFFLINE_METRICS]
    store.store(group="metric", name=ALL, node={"defaults": [*members, "_self_"], "name": ALL})
    if not OmegaConf.has_resolver("dataset_folder"):
        OmegaConf.register_new_resolver("dataset_folder", _dataset_folder)
