"""Where a config group's option lives: the folders Hydra searched when it composed the job.

Hydra finds `metric=jerk` in the first source of its search path that holds `metric/jerk.yaml`:
the study's `conf/`, then each `hydra.searchpath` entry a user adds (`pkg://own_metric.conf`,
`file:///path/to/conf`). Code that re-reads an option's YAML (the variant baseline,
`study.pipeline.variant`) looks in the same sources, in the same order, so an option from a
user's package is found there as it was by Hydra.

The project root and its `conf/` are defined here and nowhere else (relative output paths are
taken from the same root, `study.pipeline.config.project_path`).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from hydra.core.hydra_config import HydraConfig

PROJECT_ROOT = Path(__file__).resolve().parents[2]  # the checkout: conf/, notebooks/, default outputs/
CONF = PROJECT_ROOT / "conf"


def _package_dirs(package: str) -> list[Path]:
    """The folders of an importable package (`own_metric.conf`); none if it cannot be found."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return []
    return [Path(p) for p in (spec.submodule_search_locations or [])] if spec else []


def config_roots() -> list[Path]:
    """The study's `conf/`, then the folders of the running Hydra app's other config sources."""
    roots = [CONF]
    if not HydraConfig.initialized():
        return roots
    for source in HydraConfig.get().runtime.config_sources:
        if source.schema == "file":
            roots.append(Path(source.path))
        elif source.schema == "pkg":
            roots += _package_dirs(source.path)
    return list(dict.fromkeys(roots))


def option_file(group: str, choice: str) -> Path:
    """The YAML of option `choice` of `group`, from the first config source that has it."""
    roots = config_roots()
    for root in roots:
        path = root / group / f"{choice}.yaml"
        if path.is_file():
            return path
    raise FileNotFoundError(
        f"{group}={choice}: no {group}/{choice}.yaml in {', '.join(str(r) for r in roots)}; "
        f"add the folder holding {group}/ with hydra.searchpath=[pkg://your_package.conf] "
        "or hydra.searchpath=[file:///path/to/conf]"
    )
