"""Folders named from everything that shapes their content (issue 45, A): an export's pool, an audit's
dataset, and the curated copy that keeps every earlier audit's mask."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.hydra_config import HydraConfig

import study.export  # noqa: F401  (registers the export's schema)
from study.audit.config import register as register_audit
from study.pipeline.config import CONF
from study.pipeline.layout import AUDIT_RESULT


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


def _audit_dir(overrides: Sequence[str], outputs: Path) -> Path:
    """The folder `python -m study.audit <overrides>` writes into, as Hydra resolves it."""
    register_audit()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("audit", overrides=[*overrides, f"paths.outputs={outputs}"], return_hydra_config=True)
        HydraConfig.instance().set_config(cfg)
        assert Path(cfg.export.copy_to).parent == Path(cfg.hydra.run.dir).parent, "one copy per folder"
        return Path(cfg.hydra.run.dir).parent


def test_two_files_of_one_name_get_two_audit_folders(tmp_path: Path) -> None:
    a = _audit_dir([f"dataset.path={tmp_path / 'a' / 'low_dim.hdf5'}"], tmp_path)
    b = _audit_dir([f"dataset.path={tmp_path / 'b' / 'low_dim.hdf5'}"], tmp_path)
    assert a != b and a.name.startswith("low_dim-") and b.name.startswith("low_dim-")
    states = _audit_dir([f"dataset.path={tmp_path / 'a' / 'low_dim.hdf5'}", "dataset.state=[x,y]"], tmp_path)
    assert states != a, "what is read shapes the scores: another state is another folder"
    again = _audit_dir([f"dataset.path={tmp_path / 'a' / 'low_dim.hdf5'}", "metric=iforest"], tmp_path)
    assert again == a, "every metric of one dataset shares its folder"


def test_a_chosen_name_is_the_folder(tmp_path: Path) -> None:
    chosen = _audit_dir([f"dataset.path={tmp_path / 'a' / 'low_dim.hdf5'}", "dataset.name=mine"], tmp_path)
    assert chosen == tmp_path / "audit" / "mine"


def test_an_old_folder_of_this_very_file_is_still_found(tmp_path: Path) -> None:
    path = tmp_path / "a" / "low_dim.hdf5"
    old = tmp_path / "audit" / "low_dim" / "knn"
    old.mkdir(parents=True)
    (old / AUDIT_RESULT).write_text(json.dumps({"dataset": {"path": str(tmp_path / "b" / "low_dim.hdf5")}}))
    assert _audit_dir([f"dataset.path={path}"], tmp_path) != old.parent, "another file's old folder"
    (old / AUDIT_RESULT).write_text(json.dumps({"dataset": {"path": str(path)}}))
    assert _audit_dir([f"dataset.path={path}"], tmp_path) == old.parent
