"""Misleading or silent cases of issue 45 (C): each is a clear early error naming the key and the fix,
or behaves as the folder's name says."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, open_dict, read_write

from study.audit.config import DatasetConfig, ExportConfig
from study.audit.job import AuditSpec, load_dataset, run_audit
from study.data.formats import DatasetError, read_episodes
from study.pipeline.run import build_spec, main
from study.recording import RerunConfig
from tests.conftest import run_main
from tests.test_formats import _robomimic_like

SMOKE = ("scale=smoke", "rerun=off")


def _spec(compose: Callable[..., DictConfig], *overrides: str):  # noqa: ANN202
    """The typed job of `python -m study.run <overrides>`, built as RejectBeforeRun builds it."""
    config = compose(*overrides, hydra=True)
    HydraConfig.instance().set_config(config)
    task = copy.deepcopy(config)
    with read_write(task), open_dict(task):
        del task["hydra"]
    return build_spec(task, Path(config.hydra.run.dir), config.hydra.runtime.choices)


def test_an_explicit_metric_option_wins_over_the_reading(compose) -> None:  # noqa: ANN001
    spec = _spec(compose, "reading=author_code", "metric=knn", "metric.k=3")
    assert spec.metric.k == 3, "the folder says metric.k=3: the scores are k=3's"
    assert "metric.k=3" in spec.variant
    assert _spec(compose, "reading=author_code", "metric=knn").metric.k == 5, "the reading's own value"


@pytest.mark.parametrize("key", ["policy.chunk", "policy.history"])
def test_a_policy_window_longer_than_the_horizon_is_refused(
    key: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    done = run_main(main, f"{key}=1000", *SMOKE, f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode != 0 and "Traceback" not in done.stderr
    assert f"config rejected: {key}=1000 is out of range: allowed <= the testbed's horizon (" in done.stderr
    assert f"lower {key}" in done.stderr
    assert not tmp_path.exists() or not any(tmp_path.iterdir())


class Flat:
    """A metric that ranks nothing: every episode scores the same."""

    name = "flat"

    def score(self, views: object) -> np.ndarray:
        return np.zeros(len(views))  # type: ignore[arg-type]


def test_an_audit_whose_scores_all_tie_drops_nothing(tmp_path: Path) -> None:
    _robomimic_like(tmp_path / "low_dim.hdf5")
    spec = AuditSpec(
        dataset=DatasetConfig(format="robomimic", path=str(tmp_path / "low_dim.hdf5")),
        metric_name="flat",
        metric=Flat(),
        export=ExportConfig(),
        rerun=RerunConfig(mode="off"),
        out_dir=tmp_path / "audit",
    )
    with pytest.raises(ValueError, match="all 4 episodes tie at score 0, so the ranking would drop 1 of"):
        run_audit(spec, load_dataset(spec.dataset))
    assert not (tmp_path / "audit").exists(), "nothing written"


def test_demo_1_beside_demo_01_is_an_error_naming_both(tmp_path: Path) -> None:
    path = tmp_path / "low_dim.hdf5"
    _robomimic_like(path)
    with h5py.File(path, "a") as f:
        f.copy("data/demo_1", "data/demo_01")
    with pytest.raises(DatasetError, match=r"data/demo_01 and data/demo_1 are both demo index 1"):
        read_episodes("robomimic", path)


def test_overlapping_train_and_valid_splits_are_a_warning_naming_them(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "low_dim.hdf5"
    _robomimic_like(path)  # mask/train: demo_0, demo_1, demo_2
    with h5py.File(path, "a") as f:
        f.create_dataset("mask/valid", data=np.array(["demo_2", "demo_10"], dtype="S"))
    read_episodes("robomimic", path)
    assert "mask/train and mask/valid share 1 demo(s) (demo_2)" in caplog.text


def test_an_hdf5_file_given_as_lerobot_says_to_use_robomimic(tmp_path: Path) -> None:
    path = tmp_path / "low_dim.hdf5"
    _robomimic_like(path)
    with pytest.raises(DatasetError, match="this is an HDF5 file") as caught:
        read_episodes("lerobot", path)
    assert "use dataset.format=robomimic" in str(caught.value) and "meta/info.json" not in str(caught.value)


def test_a_sweep_with_one_value_out_of_range_runs_no_job(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`seed=0,-1` ran seed 0 and then refused seed -1."""
    done = run_main(
        main, "-m", "seed=0,-1", "stage=detect", *SMOKE, f"paths.outputs={tmp_path}", capture=capsys
    )
    assert done.returncode != 0 and "Traceback" not in done.stderr
    assert "config rejected before any job ran: job #1 (seed=-1" in done.stderr
    assert "seed=-1 is out of range" in done.stderr
    assert not (tmp_path / "runs").exists(), "no job ran"


@pytest.mark.parametrize("mode", [(), ("-m",)], ids=["run", "multirun"])
def test_a_typo_without_plus_says_did_you_mean(
    mode: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Hydra advised `+policy.lrr=1`, which adds a key that no code reads."""
    done = run_main(main, *mode, "policy.lrr=1", *SMOKE, f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert "unknown config key policy.lrr (did you mean policy.lr?)" in done.stderr
    assert "+policy.lrr" not in done.stderr
    assert not tmp_path.exists() or not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("job", "ignored"),
    [
        (("metric=none",), ("curation.keep_fraction=0.5",)),
        (("stage=detect",), ("policy=diffusion",)),
        (("stage=detect",), ("policy.lr=0.01",)),
    ],
)
def test_an_option_the_job_ignores_makes_no_second_folder(compose, job: tuple, ignored: tuple) -> None:  # noqa: ANN001
    plain, with_it = _spec(compose, *job, *SMOKE), _spec(compose, *job, *ignored, *SMOKE)
    assert with_it.out_dir == plain.out_dir and with_it.variant == plain.variant
    assert with_it.config_hash == plain.config_hash, "a resume finds the same job done"


def test_an_option_a_job_reads_still_names_its_folder(compose) -> None:  # noqa: ANN001
    assert "curation.keep_fraction=0.5" in _spec(compose, "metric=knn", "curation.keep_fraction=0.5").variant
    assert "policy.lr=0.01" in _spec(compose, "policy.lr=0.01").variant


def test_a_typo_in_an_audit_or_export_key_says_did_you_mean(capsys: pytest.CaptureFixture[str]) -> None:
    from study.audit.app import main as audit_main
    from study.export import main as export_main

    done = run_main(audit_main, "dataset.pathh=x.hdf5", capture=capsys)
    assert (
        done.returncode == 1
        and "unknown config key dataset.pathh (did you mean dataset.path?)" in done.stderr
    )
    done = run_main(export_main, "export.formatz=[lerobot]", capture=capsys)
    assert done.returncode == 1 and "did you mean export.formats?" in done.stderr
