"""Structured-config schema of a study job, registered in Hydra's ConfigStore.

The schema reuses the plain dataclasses of each stage, so a typo or a wrong
type in any YAML or override fails when Hydra composes the config; range
checks run in each dataclass's `__post_init__` when `to_job` builds the
typed objects, before any work starts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from study.defects import DefectParams, RegimeConfig
from study.policy import PolicyConfig
from study.sim import SimConfig

PROJECT_ROOT = Path(__file__).resolve().parent.parent


@dataclass
class ScaleConfig:
    """Sizes of one job: `paper` is the protocol, `smoke` runs in seconds."""

    name: str = "paper"
    pool_size: int = 400
    n_train: int = 150
    n_rollouts: int = 50


@dataclass
class CurationConfig:
    keep_fraction: float | None = None  # None: 1 - contamination, so oracle keeps exactly the clean demos


@dataclass
class RerunConfig:
    mode: str = "save"  # off | save | spawn
    max_demos: int = 400  # demos whose paths are logged
    max_rollouts: int = 50  # rollouts logged in full (the first k)


@dataclass
class PathsConfig:
    outputs: str = "outputs"  # relative paths are taken from the project root, not the cwd


@dataclass
class StudyConfig:
    seed: int = 42
    threads: int = 1
    paths: PathsConfig = field(default_factory=PathsConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    defects: DefectParams = field(default_factory=DefectParams)
    regime: RegimeConfig = MISSING
    metric: Any = MISSING  # per-metric parameters; validated by the metric's own dataclass
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    scale: ScaleConfig = field(default_factory=ScaleConfig)
    curation: CurationConfig = field(default_factory=CurationConfig)
    rerun: RerunConfig = field(default_factory=RerunConfig)


def register() -> None:
    store = ConfigStore.instance()
    store.store(name="study_schema", node=StudyConfig)
    if not OmegaConf.has_resolver("project_path"):
        OmegaConf.register_new_resolver("project_path", project_path)
    if not OmegaConf.has_resolver("reciprocal"):  # a sample rate from a period: rate_hz = 1 / sim.dt
        OmegaConf.register_new_resolver("reciprocal", lambda x: 1.0 / float(x))


def project_path(path: str) -> str:
    """Absolute path; a relative one is taken from the project root."""
    p = Path(path).expanduser()
    return str(p if p.is_absolute() else PROJECT_ROOT / p)


def outputs_dir(cfg: DictConfig) -> Path:
    return Path(project_path(cfg.paths.outputs))
