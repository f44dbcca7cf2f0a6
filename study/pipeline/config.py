"""Structured-config schema of a study job, registered in Hydra's ConfigStore.

The schema reuses the plain dataclasses of each stage, so a typo or a wrong
type in any YAML or override fails when Hydra composes the config; range
checks run in each dataclass's `__post_init__` when `to_job` builds the
typed objects, before any work starts.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from study.checks import require, require_all, require_int
from study.data.defects import DefectParams, RegimeConfig
from study.evaluate.rollouts import EvalConfig
from study.learn.curation import CurationConfig
from study.learn.policy import PolicyConfig
from study.pipeline import layout
from study.pipeline.reading import ReadingConfig
from study.pipeline.variant import choices_of, differences, variant_name
from study.recording.stream import RerunConfig
from study.sim.env import SimConfig

PROJECT_ROOT = Path(__file__).resolve().parents[2]


FULL, DETECT = "full", "detect"  # a job's stages: all of it, or stop after scoring
STAGES = (FULL, DETECT)
MAX_SEED = 2**32 - 1  # numpy's SeedSequence and torch.manual_seed both take it


@dataclass
class ScaleConfig:
    """Sizes of one job: `paper` is the protocol, `smoke` runs in seconds."""

    name: str = "paper"
    pool_size: int = 400
    n_train: int = 150
    n_rollouts: int = 50
    n_eval: int = 500  # the large evaluation; its first n_rollouts episodes are the protocol's

    def __post_init__(self) -> None:
        rules = {k: (getattr(self, k) >= 1, ">= 1") for k in ("pool_size", "n_train", "n_rollouts")}
        rules["n_eval"] = (self.n_eval >= self.n_rollouts, f">= scale.n_rollouts ({self.n_rollouts})")
        require_all("scale", self, rules)


@dataclass
class PathsConfig:
    outputs: str = "outputs"  # relative paths are taken from the project root, not the cwd


@dataclass
class StudyConfig:
    seed: int = 42
    threads: int = 1
    stage: str = "full"  # full | detect: stop after scoring, for detection sweeps
    paths: PathsConfig = field(default_factory=PathsConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    defects: DefectParams = field(default_factory=DefectParams)
    regime: RegimeConfig = MISSING
    metric: Any = MISSING  # per-metric parameters; validated by the metric's own dataclass
    reading: ReadingConfig = field(default_factory=ReadingConfig)  # conf/reading/: the paper's open choices
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    scale: ScaleConfig = field(default_factory=ScaleConfig)
    curation: CurationConfig = field(default_factory=CurationConfig)
    rerun: RerunConfig = field(default_factory=RerunConfig)
    evaluation: EvalConfig = field(default_factory=EvalConfig)

    def __post_init__(self) -> None:
        require_int("seed", self.seed, 0, MAX_SEED)
        require_int("threads", self.threads, 1)
        require(self.stage in STAGES, "stage", self.stage, " | ".join(STAGES))


def register() -> None:
    """The schema and the resolvers: what composing needs, also through the compose API."""
    store = ConfigStore.instance()
    store.store(name="study_schema", node=StudyConfig)
    if not OmegaConf.has_resolver("project_path"):
        OmegaConf.register_new_resolver("project_path", project_path)
    if not OmegaConf.has_resolver("job_subdir"):
        OmegaConf.register_new_resolver("job_subdir", job_subdir)
    if not OmegaConf.has_resolver("reciprocal"):  # a sample rate from a period: rate_hz = 1 / sim.dt
        OmegaConf.register_new_resolver("reciprocal", lambda x: 1.0 / float(x))


def project_path(path: str) -> str:
    """Absolute path; a relative one is taken from the project root."""
    p = Path(path).expanduser()
    return str(p if p.is_absolute() else PROJECT_ROOT / p)


def outputs_dir(cfg: DictConfig) -> Path:
    return Path(project_path(cfg.paths.outputs))


def job_variant(cfg: DictConfig, runtime_choices: Mapping[str, Any] | None = None) -> dict[str, str]:
    """What sets this job apart from the defaults (see `study.pipeline.variant`)."""
    return differences(cfg, choices_of(cfg, runtime_choices), StudyConfig)


def job_subdir(*, _root_: DictConfig) -> str:
    """Resolver for Hydra's run and sweep dirs: the job folder, relative to `paths.outputs`."""
    choices = _root_.hydra.runtime.choices if "hydra" in _root_ else None
    folder = layout.job_dir(
        Path("."),
        str(_root_.scale.name),
        str(_root_.regime.name),
        str(_root_.metric.name),
        int(_root_.seed),
        variant_name(job_variant(_root_, choices)),
    )
    return folder.as_posix()
