"""The metric registry owns the metric names: the YAMLs, the sweeps and the folders agree with it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from hydra.errors import InstantiationException
from hydra.utils import get_class

from study.audit.config import dataset_folder
from study.metrics import (
    CONDITIONS,
    DETECTORS,
    FAMILIES,
    METRICS,
    NO_CURATION,
    ORACLE,
    PAPER_CONDITIONS,
    PAPER_DETECTORS,
    POLICY_AWARE_METRICS,
    register_metric,
)
from study.metrics.registry import registered
from study.pipeline import layout
from study.pipeline.config import CONF, PROJECT_ROOT
from study.pipeline.run import build_spec

# What each sweep runs, as sets of the registry (never names typed here): a new sweep says which.
SWEPT = {
    "paper": PAPER_CONDITIONS,
    "readings": PAPER_CONDITIONS,
    "robustness": PAPER_CONDITIONS,
    "severity": PAPER_DETECTORS,  # detection only: nothing to compare with oracle or none
    "policy_aware": (*POLICY_AWARE_METRICS, ORACLE, NO_CURATION),
    "dose": (NO_CURATION,),  # the oracle's curve is its own run (`make dose`)
    "policy_class": (NO_CURATION,),  # each class's harm without curation; its grid is `paper`'s
    "fetch": PAPER_CONDITIONS,
    "length": (*PAPER_DETECTORS, "gripper_timing"),  # detection only, the follow-up's metric beside
    "followup": (*PAPER_DETECTORS, "gripper_timing", ORACLE, NO_CURATION),
    "validate": (NO_CURATION,),  # the instrument check trains on whole pools
}


def test_the_metric_yamls_are_the_registrys_conditions(compose) -> None:
    """conf/metric/<name>.yaml says `name: <name>` and builds the class registered as <name>."""
    assert sorted(p.stem for p in (CONF / "metric").glob("*.yaml")) == sorted(CONDITIONS)
    for name in CONDITIONS:
        metric = compose(f"metric={name}").metric
        assert metric.name == name
        if name in (ORACLE, NO_CURATION):
            assert metric._target_ is None
        else:
            assert get_class(metric._target_) is METRICS[name]


def test_the_registry_lists_the_papers_seven_in_its_order_then_the_others() -> None:
    assert DETECTORS[: len(PAPER_DETECTORS)] == PAPER_DETECTORS and len(PAPER_DETECTORS) == 7
    assert DETECTORS[len(PAPER_DETECTORS) :] == (*POLICY_AWARE_METRICS, "gripper_timing")
    assert [e.order for e in registered()] == sorted(e.order for e in registered())
    assert {cls.family for cls in METRICS.values()} == set(FAMILIES)
    assert all(cls.family != "policy-aware" for cls in map(METRICS.get, PAPER_DETECTORS))


@pytest.mark.parametrize("experiment", sorted(p.stem for p in (CONF / "experiment").glob("*.yaml")))
def test_every_sweep_runs_a_set_of_the_registry(compose, experiment: str) -> None:
    """A sweep of several metrics reads its list from the registry (`${metrics:<list>}`), so a renamed
    or added metric cannot leave one behind; composed, it is the registry's set in its order."""
    assert experiment in SWEPT, f"conf/experiment/{experiment}.yaml: say which metrics it sweeps in SWEPT"
    params = compose(f"+experiment={experiment}", hydra=True).hydra.sweeper.params
    assert tuple(str(params.metric).split(",")) == SWEPT[experiment]
    typed = yaml.safe_load((CONF / "experiment" / f"{experiment}.yaml").read_text())["hydra"]["sweeper"]
    if len(SWEPT[experiment]) > 1:
        assert typed["params"]["metric"].startswith("${metrics:"), f"{experiment}.yaml types its metric list"


def test_a_sweep_naming_an_unknown_metric_list_fails_naming_the_lists(compose) -> None:
    cfg = compose("+experiment=paper", "hydra.sweeper.params.metric=${metrics:paper_metrix}", hydra=True)
    with pytest.raises(Exception, match=r"paper_metrix.*paper_conditions"):
        str(cfg.hydra.sweeper.params.metric)


def test_a_study_metric_under_another_name_is_refused_when_built(compose, tmp_path: Path) -> None:
    with pytest.raises(InstantiationException, match=r"metric\.name='knn2'.*KNN.*conf/metric/knn\.yaml"):
        build_spec(compose("metric=knn", "metric.name=knn2", "scale=smoke"), tmp_path)


def test_the_decorator_refuses_a_taken_name_or_place_and_an_unknown_family() -> None:
    with pytest.raises(ValueError, match="'knn' is taken by KNN"):
        _register("knn", 99, "state-aware")
    with pytest.raises(ValueError, match="order=6 is taken by metric 'knn'"):
        _register("probe", 6, "state-aware")
    with pytest.raises(ValueError, match="family must be one of action-only"):
        _register("probe", 99, "policy aware")
    with pytest.raises(TypeError, match="declares its name"):
        register_metric(order=99)(type("Nameless", (), {"family": "state-aware", "label": "x"}))
    assert [e.name for e in registered()] == list(DETECTORS)  # a refused class leaves nothing behind


def _register(name: str, order: int, family: str) -> None:
    cls = dataclass(type("Probe", (), {"__annotations__": {"name": "str"}, "name": name}))
    cls.family, cls.label = family, "probe"
    register_metric(order=order)(cls)


def test_the_audit_folders_are_the_layouts(compose) -> None:
    """(The export's folder is layout.export_dir: test_audit's `exported` finds the CLI's files there.)"""
    audit = compose("metric=knn", "dataset.path=/data/my_pusht", config_name="audit", hydra=True)
    outputs = PROJECT_ROOT / "outputs"
    name = dataset_folder(outputs, {"path": "/data/my_pusht", "format": "lerobot"})
    assert name.startswith("my_pusht-"), "the readable name and a hash of the resolved path"
    assert Path(audit.hydra.run.dir) == layout.audit_dir(outputs, name, "knn")
    assert Path(audit.hydra.sweep.dir) / audit.hydra.sweep.subdir == layout.audit_dir(outputs, name, "knn")
    assert Path(audit.export.copy_to) == layout.curated_copy(outputs, name)
