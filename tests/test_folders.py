"""Folders named from everything that shapes their content (issue 45, A): an export's pool, an audit's
dataset, and the curated copy that keeps every earlier audit's mask."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.hydra_config import HydraConfig

import study.export  # noqa: F401  (registers the export's schema)
from study.pipeline.config import CONF


def _export_dir(overrides: Sequence[str], outputs: Path) -> Path:
    """The folder `python -m study.export <overrides>` writes into, as Hydra resolves it."""
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("export", overrides=[*overrides, f"paths.outputs={outputs}"], return_hydra_config=True)
        HydraConfig.instance().set_config(cfg)
        return Path(cfg.hydra.run.dir)


@pytest.mark.parametrize(
    ("overrides", "suffix"),
    [
        (["sim=compliant"], "-sim=compliant"),
        (["defects.tremor_amplitude=0.01"], "-defects.tremor_amplitude=0.01"),
        (["testbed.episode_end=success"], "-testbed.episode_end=success"),
    ],
)
def test_an_export_of_other_physics_has_its_own_folder(
    tmp_path: Path, overrides: list[str], suffix: str
) -> None:
    default = _export_dir([], tmp_path)
    assert default == tmp_path / "export" / "subtle-seed42-n400"  # today's name, exactly
    assert _export_dir(overrides, tmp_path) == default.with_name(default.name + suffix)


def test_options_that_shape_no_pool_keep_the_default_export_folder(tmp_path: Path) -> None:
    assert _export_dir(["policy=diffusion"], tmp_path) == _export_dir([], tmp_path)
