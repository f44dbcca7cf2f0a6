"""Structured-config schema of a study job, registered in Hydra's ConfigStore, and the study's
configs composed as `python -m study.run` composes them.

The schema reuses the plain dataclasses of each stage, so a typo or a wrong
type in any YAML or override fails when Hydra composes the config; range
checks run in each dataclass's `__post_init__` when `OmegaConf.to_object`
builds the typed objects (`study.pipeline.run.build_spec`), before any work starts.

Code outside `@hydra.main` (a job folder's variant, a report's grid of expected
jobs) composes through Hydra's compose API (`composed`) and reads a sweep through
Hydra's override parser (`experiment_grid`), never by reading YAML itself.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cache, lru_cache
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import MISSING, DictConfig, OmegaConf

from study.checks import ConfigError, require, require_all, require_int
from study.data.defects import DefectParams, RegimeConfig
from study.evaluate.rollouts import EvalConfig
from study.learn.curation import CurationConfig
from study.learn.policy import PolicyConfig
from study.metrics import sweep_list
from study.pipeline import layout
from study.pipeline.detection import DetectionConfig
from study.pipeline.reading import ReadingConfig
from study.pipeline.variant import POOL_SECTIONS, choices_of, differences, ignored, variant_name, without
from study.recording.stream import RerunConfig
from study.testbed import SimConfig, TaskConfig, Testbed, TestbedConfig, make_testbed

PROJECT_ROOT = Path(__file__).resolve().parents[2]
CONF = PROJECT_ROOT / "conf"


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
    testbed: TestbedConfig = field(default_factory=TestbedConfig)  # conf/testbed/: numpy | fetch
    task: TaskConfig = field(default_factory=TaskConfig)  # conf/task/: what the testbed's world is asked
    sim: SimConfig = field(default_factory=SimConfig)  # the NumPy testbed's physics
    defects: DefectParams = field(default_factory=DefectParams)
    regime: RegimeConfig = MISSING
    metric: Any = MISSING  # per-metric parameters; validated by the metric's own dataclass
    reading: ReadingConfig = field(default_factory=ReadingConfig)  # conf/reading/: the paper's open choices
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    scale: ScaleConfig = field(default_factory=ScaleConfig)
    curation: CurationConfig = field(default_factory=CurationConfig)
    rerun: RerunConfig = field(default_factory=RerunConfig)
    evaluation: EvalConfig = field(default_factory=EvalConfig)
    detection: DetectionConfig = field(default_factory=DetectionConfig)  # length control of the metrics

    def __post_init__(self) -> None:
        require_int("seed", self.seed, 0, MAX_SEED)
        require_int("threads", self.threads, 1)
        require(self.stage in STAGES, "stage", self.stage, " | ".join(STAGES))


def register() -> None:
    """The schema and the resolvers: what composing needs, also through the compose API."""
    store = ConfigStore.instance()
    store.store(name="study_schema", node=StudyConfig)
    resolvers = {
        "project_path": _project_path_or_exit,
        "job_subdir": job_subdir,
        "reciprocal": lambda x: 1.0 / float(x),  # a sample rate from a period: rate_hz = 1 / sim.dt
        "metrics": sweep_list,  # a sweep's metric list from the registry (conf/experiment/*.yaml)
        # The folders of `python -m study.audit` and `python -m study.export`: the layout's.
        "audit_dataset_dir": _under_outputs(layout.audit_dataset_dir),
        "audit_dir": _under_outputs(layout.audit_dir),
        "curated_copy": _under_outputs(layout.curated_copy),
        "export_dir": export_subdir,
    }
    for name, resolver in resolvers.items():
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, resolver)


def project_path(path: str) -> str:
    """Absolute path; a relative one is taken from the project root. An empty one is refused: it
    would be the project root itself, and a sweep would write runs/ into the repository."""
    if not str(path).strip():
        raise ConfigError(
            f"paths.outputs (or --outputs) = {path!r} is empty: name the outputs folder, e.g. "
            "paths.outputs=outputs (relative paths are taken from the project root)"
        )
    p = Path(path).expanduser()
    return str(p if p.is_absolute() else PROJECT_ROOT / p)


def _project_path_or_exit(path: str) -> str:
    """`project_path` as a resolver: a refusal ends the command with its one line. OmegaConf wraps a
    resolver's error, and Hydra prints the whole traceback of one raised outside the task."""
    try:
        return project_path(path)
    except ConfigError as err:
        raise SystemExit(f"config rejected: {err}") from None


def _under_outputs(folder: Callable[..., Path]) -> Callable[..., str]:
    """A resolver for a layout folder: `${name:${paths.outputs},<its other arguments>}`."""
    return lambda outputs, *parts: str(folder(Path(_project_path_or_exit(outputs)), *parts))


def export_subdir(*, _root_: DictConfig) -> str:
    """Resolver for the export's run dir: the folder of one pool (the pool of a study job with the same
    choices), with the pool's variant when its physics or defects differ from the defaults."""
    outputs = Path(_project_path_or_exit(str(_root_.paths.outputs)))
    choices = _root_.hydra.runtime.choices if "hydra" in _root_ else None
    pool = layout.pool_name(str(_root_.regime.name), int(_root_.seed), int(_root_.scale.pool_size))
    return str(layout.export_dir(outputs, pool, variant_name(export_variant(_root_, choices))))


def export_variant(cfg: DictConfig, runtime_choices: Mapping[str, Any] | None = None) -> dict[str, str]:
    """What sets an exported pool apart from the default pool of its (regime, seed, pool size)."""
    defaults = default_choices()
    choices = {g: c for g, c in choices_of(cfg, runtime_choices, defaults).items() if g in defaults}
    return differences(cfg, baseline(cfg, choices), choices, defaults, POOL_SECTIONS)


def outputs_dir(cfg: DictConfig) -> Path:
    return Path(project_path(cfg.paths.outputs))


@contextmanager
def hydra_session() -> Iterator[None]:
    """Hydra's compose API on `conf/`: the running app's (inside `@hydra.main`, or a caller's
    `initialize_config_dir`), else one initialised for the block."""
    if GlobalHydra.instance().is_initialized():
        yield
        return
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        yield


def composed(overrides: Sequence[str] = (), hydra: bool = False) -> DictConfig:
    """`conf/config.yaml` with `overrides`, composed by Hydra (with its `hydra` node if asked)."""
    register()
    with hydra_session():
        return compose("config", overrides=list(overrides), return_hydra_config=hydra)


def composed_testbed(overrides: Sequence[str] = ()) -> Testbed:
    """The testbed a job composed with `overrides` runs on (the default one for none)."""
    cfg = composed(overrides)
    return world_of(OmegaConf.to_object(cfg))


def composed_regime(name: str) -> RegimeConfig:
    """The regime `conf/regime/<name>.yaml` composes (the paper's two, or one injector alone)."""
    return OmegaConf.to_object(composed([f"regime={name}"]).regime)


def world_of(typed: StudyConfig) -> Testbed:
    """The world a typed study config runs in: its testbed, with its physics, under its task."""
    return make_testbed(typed.testbed, typed.sim, typed.task)


@cache
def default_choices() -> dict[str, str]:
    """The option each of the study's groups takes in `conf/config.yaml`'s defaults list (Hydra's
    own groups, `hydra/...`, shape no number)."""
    choices = composed(hydra=True).hydra.runtime.choices
    return {str(g): str(c) for g, c in choices.items() if c is not None and not str(g).startswith("hydra/")}


def experiment_grid(name: str) -> dict[str, list[str]]:
    """The values `+experiment=<name>` sweeps, per key (a `+` dropped), expanded by Hydra's override
    parser as its sweeper expands them: `a,b`, `range(0,10)`, `glob(*)` over the group's options."""
    with hydra_session():
        params = composed([f"+experiment={name}"], hydra=True).hydra.sweeper.params
        parser = OverridesParser.create(config_loader=GlobalHydra.instance().config_loader())
        overrides = parser.parse_overrides([f"{key}={value}" for key, value in params.items()])
    return {
        o.key_or_group: list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.get_value_string()]
        for o in overrides
    }


def job_variant(cfg: DictConfig, runtime_choices: Mapping[str, Any] | None = None) -> dict[str, str]:
    """What sets this job apart from the defaults (see `study.pipeline.variant`)."""
    defaults = default_choices()
    choices = choices_of(cfg, runtime_choices, defaults)
    variant = without(differences(cfg, baseline(cfg, choices), choices, defaults), ignored(cfg))
    instrument = str((runtime_choices or {}).get("instrument") or "")
    if instrument and any(choices.get(g) != c for g, c in instrument_choices(instrument).items()):
        return {"instrument": instrument} | variant  # broken up by a later override: say so in the folder
    return variant


@cache
def instrument_choices(name: str) -> dict[str, str]:
    """The group options `+instrument=<name>` chooses (its sim and policy)."""
    choices = composed([f"+instrument={name}"], hydra=True).hydra.runtime.choices
    return {g: str(choices[g]) for g in ("sim", "policy") if choices.get(g) is not None}


def baseline(cfg: DictConfig, choices: Mapping[str, str]) -> DictConfig:
    """What the defaults list composes for these group choices (and this seed, paths and config
    search path), read-only: each distinct one is composed once per process, as a sweep asks per job."""
    paths = json.dumps(OmegaConf.to_container(cfg.paths, resolve=True), sort_keys=True)
    return _baseline(tuple(choices.items()), search_path(cfg), int(cfg.seed), paths)


def search_path(cfg: DictConfig) -> tuple[str, ...]:
    """The `hydra.searchpath` the job was composed with (a user's `pkg://` or `file://` configs)."""
    if "hydra" in cfg:
        return tuple(str(p) for p in cfg.hydra.searchpath)
    return tuple(str(p) for p in HydraConfig.get().searchpath) if HydraConfig.initialized() else ()


@lru_cache(maxsize=256)
def _baseline(
    choices: tuple[tuple[str, str], ...], searchpath: tuple[str, ...], seed: int, paths: str
) -> DictConfig:
    base = OmegaConf.merge(_composed(choices, searchpath), {"seed": seed, "paths": json.loads(paths)})
    OmegaConf.set_readonly(base, True)
    return base


@cache
def _composed(choices: tuple[tuple[str, str], ...], searchpath: tuple[str, ...]) -> DictConfig:
    """The defaults list with these choices (the costly part, shared by every seed)."""
    overrides = [f"{group}={choice}" for group, choice in choices]
    if searchpath:
        quoted = ",".join("'" + p.replace("'", "\\'") + "'" for p in searchpath)
        overrides.append(f"hydra.searchpath=[{quoted}]")
    base = composed(overrides)
    OmegaConf.set_readonly(base, True)
    return base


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
