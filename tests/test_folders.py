"""Folders named from everything that shapes their content (issue 45, A): an export's pool, an audit's
dataset, and the curated copy that keeps every earlier audit's mask."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

import h5py
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.hydra_config import HydraConfig

import study.export  # noqa: F401  (registers the export's schema)
from study.audit.config import ExportConfig
from study.audit.config import register as register_audit
from study.audit.exports import write_filter_keys
from study.data.formats import filter_keys
from study.pipeline.config import CONF
from study.pipeline.layout import AUDIT_RESULT, CURATED
from tests.test_formats import _robomimic_like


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


def test_a_rebuilt_curated_copy_keeps_the_earlier_masks_or_says_why_not(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    source, copy = tmp_path / "low_dim.hdf5", tmp_path / "audit" / CURATED
    _robomimic_like(source)
    export = ExportConfig()
    write_filter_keys(source, {"knn": ["demo_0", "demo_10"]}, export, copy)
    os.utime(source, ns=(1, 1))  # the source is touched: the copy is rebuilt
    written = write_filter_keys(source, {"length": ["demo_1"]}, export, copy)
    masks = filter_keys(copy)
    assert masks["audit_knn"] == ["demo_0", "demo_10"] and masks["audit_length"] == ["demo_1"]
    assert "mask/audit_knn" in written["rebuilt_copy"]["carried"]
    assert "mask/audit_knn carried over" in caplog.text

    with h5py.File(source, "a") as f:  # a demo the earlier mask lists is gone
        del f["data/demo_10"]
    written = write_filter_keys(source, {"length": ["demo_1"]}, export, copy)
    assert "audit_knn" not in filter_keys(copy)
    assert "demo_10" in written["rebuilt_copy"]["dropped"]["mask/audit_knn"]
    assert "mask/audit_knn dropped" in caplog.text
