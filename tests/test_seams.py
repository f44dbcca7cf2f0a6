"""One seam per axis: a testbed (and a dataset format) from outside the study is one module and one YAML.

The toy ones live in `tests/seams/` and are found through `hydra.searchpath`, as a user's are."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pandas as pd
import pytest
from omegaconf import OmegaConf

from study.checks import ConfigError
from study.pipeline.config import PROJECT_ROOT, composed
from study.testbed import TestbedConfig, make_testbed

from .conftest import cli, run_main

SEAMS = PROJECT_ROOT / "tests" / "seams"
SEARCH = f"hydra.searchpath=[file://{SEAMS / 'conf'}]"
STUDY = PROJECT_ROOT / "study"
# The packages past the world: none of them may reach into the NumPy simulator.
PAST_THE_WORLD = (
    "data", "metrics", "learn", "evaluate", "recording", "pipeline",
    "report", "audit", "fit", "bench", "validate",
)  # fmt: skip


def test_a_testbed_from_tests_runs_a_smoke_job_through_the_cli(tmp_path: Path) -> None:
    done = cli(
        "study.run", "testbed=toy", "regime=structural", "metric=length", "scale=smoke", "stage=detect",
        "rerun=off", f"paths.outputs={tmp_path}", SEARCH,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    job = tmp_path / "runs" / "smoke" / "structural" / "length" / "testbed=toy,stage=detect" / "seed=42"
    assert json.loads((job / "result.json").read_text())["status"] == "ok"
    scores = pd.read_csv(job / "scores.csv")
    assert len(scores) == 40 and set(scores["score"].abs()) == {60.0}  # the toy's own 60-step horizon


def test_a_testbed_options_are_checked_by_its_own_schema() -> None:
    with pytest.raises(ConfigError, match=r"testbed\.options\.horizn.*takes horizon"):
        TestbedConfig(_target_="tests.seams.toy_testbed.ToyTestbed", name="toy", options={"horizn": 50})
    with pytest.raises(ConfigError, match="testbed.name='numpy' but .* is the testbed 'toy'"):
        TestbedConfig(_target_="tests.seams.toy_testbed.ToyTestbed", name="numpy")
    with pytest.raises(
        ConfigError, match="is not registered: decorate it with @study.testbed.register_testbed"
    ):
        TestbedConfig(_target_="study.sim.env.PickPlaceEnv", name="numpy")
    with pytest.raises(ConfigError, match="cannot be imported"):
        TestbedConfig(_target_="tests.seams.nowhere.Testbed")


def test_the_fetch_testbed_declares_what_it_cannot_do() -> None:
    typed = OmegaConf.to_object(composed(["testbed=fetch"]))
    fetch = make_testbed(typed.testbed, typed.sim)
    assert fetch.release_threshold is None and fetch.pool_files() is None
    numpy = make_testbed(*(lambda t: (t.testbed, t.sim))(OmegaConf.to_object(composed())))
    assert numpy.release_threshold == typed.sim.contact_closure and numpy.pool_files() is not None


def test_an_export_of_a_testbed_that_cannot_be_exported_is_refused(tmp_path: Path, capsys) -> None:
    from study.export import main

    ran = run_main(main, "testbed=fetch", "scale=smoke", f"paths.outputs={tmp_path}", capture=capsys)
    assert ran.returncode == 1 and "testbed=fetch: its pools cannot be exported" in ran.stderr
    assert not (tmp_path / "export").exists()


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    return names | {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}


def test_only_the_numpy_testbed_imports_the_numpy_simulator() -> None:
    leaks = [
        str(path.relative_to(STUDY))
        for package in PAST_THE_WORLD
        for path in sorted((STUDY / package).rglob("*.py"))
        if any(name == "study.sim" or name.startswith("study.sim.") for name in _imports(path))
    ]
    assert leaks == []


def test_no_module_asks_a_testbed_its_name() -> None:
    """The NumPy testbed's name is written where it is declared and nowhere else in `study/`."""
    hits = [
        f"{path.relative_to(STUDY)}:{n}"
        for path in sorted(STUDY.rglob("*.py"))
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if '"numpy"' in line
    ]
    assert hits == ["testbed/numpy_sim.py:" + str(_declared_line())]


def _declared_line() -> int:
    lines = (STUDY / "testbed" / "numpy_sim.py").read_text().splitlines()
    return next(n for n, line in enumerate(lines, 1) if 'name: ClassVar[str] = "numpy"' in line)


def test_a_dataset_format_from_tests_is_audited_through_the_cli(tmp_path: Path) -> None:
    from tests.seams.toy_format import write_toy

    data = tmp_path / "toy.npz"
    write_toy(data, [30, 40, 50, 60, 70, 80, 90, 100])
    done = cli(
        "study.audit", "dataset.format=tests.seams.toy_format:TOY", f"dataset.path={data}", "metric=length",
        "dataset.keep_fraction=0.5", "rerun=off", f"paths.outputs={tmp_path / 'out'}",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    [audit] = (tmp_path / "out").rglob("audit.json")
    result = json.loads(audit.read_text())
    assert result["dataset"]["format"] == "toy_npz" and result["n_dropped"] == 4
    assert json.loads(Path(result["exports"]["drop_list"]).read_text()) == [
        0,
        1,
        2,
        3,
    ]  # the shortest: length prefers the long
    assert result["exports"]["toy_npz_command"] is None and "listed in" in done.stdout


def test_a_format_that_is_not_registered_is_named_with_the_fix() -> None:
    from study.data.formats import dataset_format

    with pytest.raises(
        ValueError, match=r"dataset.format='parquet' is not a known format: allowed lerobot \| robomimic"
    ):
        dataset_format("parquet")
    with pytest.raises(ValueError, match="is not registered: make it a DatasetFormat"):
        dataset_format("tests.seams.toy_format:write_toy")


@pytest.fixture(scope="module")
def worker_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One batched sweep whose worker process imports both a user's injector (the regime names it) and a
    user's policy class (the policy YAML names it): the toy policy trains on the toy injector's pool."""
    outputs = tmp_path_factory.mktemp("worker_sweep")
    done = cli(
        "study.run", "-m", "regime=bias", "policy=jittered", "metric=none", "scale=smoke", "rerun=off",
        "hydra/launcher=batched", f"paths.outputs={outputs}", SEARCH,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return outputs / "runs" / "smoke" / "bias" / "none" / "policy=jittered" / "seed=42"


def test_an_injector_from_tests_contaminates_a_pool_through_the_cli(worker_sweep: Path) -> None:
    """In a batched sweep's worker processes too, which import the injector from the regime's entry."""
    scores = pd.read_csv(worker_sweep / "scores.csv")
    assert (scores["defect"] == "bias").sum() == 16 and set(scores["defect"]) == {
        "bias",
        "clean",
    }  # 40% of 40


def test_an_injector_named_wrongly_is_refused_with_the_fix() -> None:
    from study.data.defects import RegimeConfig

    with pytest.raises(
        ValueError, match=r"unknown injector 'shake'; known: action_noise, .*<module>:<Class>"
    ):
        RegimeConfig("r", ["shake"], 0.4)
    with pytest.raises(
        ValueError, match="is not registered: decorate its class with @study.data.injectors.register_injector"
    ):
        RegimeConfig("r", ["tests.seams.toy_injector:DefectLabel"], 0.4)
    assert RegimeConfig("r", ["tests.seams.toy_injector:Bias"], 0.4).names == ["bias"]


def test_a_policy_class_from_tests_trains_and_is_evaluated_through_the_cli(worker_sweep: Path) -> None:
    result = json.loads((worker_sweep / "result.json").read_text())
    assert result["status"] == "ok" and 0.0 <= result["success_rate"] <= 1.0 and result["final_loss"] > 0


def test_a_policy_class_the_stacked_trainer_cannot_stack_is_refused() -> None:
    import numpy as np
    import torch

    from study.learn.factory import build_policy
    from study.learn.policy import PolicyConfig
    from tests.seams.toy_policy import JitteredBC

    class Squashed(JitteredBC):
        def __init__(self, obs, actions, config) -> None:  # type: ignore[no-untyped-def]
            super().__init__(obs, actions, config)
            self.net.append(torch.nn.Tanh())

    from study.learn.registry import check_stackable

    policy = build_policy(
        np.zeros((4, 11)), np.zeros((4, 7)), PolicyConfig(objective="tests.seams.toy_policy:JitteredBC")
    )
    check_stackable(policy)  # the toy's own net stacks
    with pytest.raises(TypeError, match="must be an nn.Sequential of Linear and ReLU layers"):
        check_stackable(Squashed(np.zeros((4, 11)), np.zeros((4, 7)), PolicyConfig()))
    with pytest.raises(
        ValueError, match=r"policy.objective='ddpm' is out of range: allowed regression \| flow"
    ):
        PolicyConfig(objective="ddpm")


def test_a_task_from_tests_changes_what_the_expert_does_through_the_cli(tmp_path: Path) -> None:
    """Demos that stop once placed are shorter with the goal 10 cm nearer; the folder names the task."""
    common = ["regime=clean", "metric=length", "scale=smoke", "stage=detect", "rerun=off",
              "testbed.episode_end=success", f"paths.outputs={tmp_path}", SEARCH]  # fmt: skip
    done = cli("study.run", "-m", "task=pick_place,near", *common)  # two jobs, one process
    assert done.returncode == 0, done.stderr
    runs = tmp_path / "runs" / "smoke" / "clean" / "length"
    default = pd.read_csv(runs / "stage=detect,testbed.episode_end=success" / "seed=42" / "scores.csv")
    near = pd.read_csv(runs / "task=near,stage=detect,testbed.episode_end=success" / "seed=42" / "scores.csv")
    assert near["length"].mean() < default["length"].mean() - 3


def test_a_task_refuses_a_testbed_it_is_not_defined_on() -> None:
    from study.testbed import TaskConfig

    typed = OmegaConf.to_object(composed(["testbed=fetch"]))
    with pytest.raises(
        ConfigError, match="task=near is defined on the NumPy testbed only, not testbed=fetch"
    ):
        make_testbed(typed.testbed, typed.sim, TaskConfig(_target_="tests.seams.toy_task.Near", name="near"))
