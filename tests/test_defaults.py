"""The YAML owns every default: what `conf/config.yaml` composes equals the schema's dataclass defaults.

A dataclass default that drifted from its YAML would change what code that builds a config by hand
runs (a bench, a test) without changing any job, so the two are held equal here."""

from __future__ import annotations

import dataclasses
from typing import Any

from omegaconf import OmegaConf

from study.pipeline.config import StudyConfig, composed

COMPOSED_ONLY = ("regime", "metric")  # no schema default: a group the defaults list must choose
# A schema whose defaults are the base option every other option of its group extends, not the
# default choice: PolicyConfig() is the paper's one-step learner (conf/policy/mlp.yaml), which the
# default `policy: chunk` extends with its chunk of 10 (tests and benches build it by hand).
BASE_OPTION = {"policy": "mlp"}


def _plain(value: Any) -> Any:
    """Dataclasses as dicts, tuples as lists: YAML has no tuples."""
    if dataclasses.is_dataclass(value):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def test_the_composed_defaults_equal_the_schema_defaults() -> None:
    typed = OmegaConf.to_object(composed())
    drift = {}
    for f in dataclasses.fields(StudyConfig):
        if f.name in COMPOSED_ONLY or f.name in BASE_OPTION:
            continue
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        got, want = _plain(getattr(typed, f.name)), _plain(default)
        if isinstance(got, dict):
            drift |= {f"{f.name}.{k}": (v, want.get(k)) for k, v in got.items() if v != want.get(k)}
        elif got != want:
            drift[f.name] = (got, want)
    assert drift == {}, "conf/ and the dataclass defaults disagree (composed, schema): " + str(drift)


def test_a_schema_that_is_its_groups_base_equals_the_base_option() -> None:
    for group, option in BASE_OPTION.items():
        typed = OmegaConf.to_object(composed([f"{group}={option}"]))
        default = next(f for f in dataclasses.fields(StudyConfig) if f.name == group).default_factory()
        assert _plain(getattr(typed, group)) == _plain(default), f"conf/{group}/{option}.yaml"


def test_the_ensemble_yaml_and_class_name_the_same_default_members() -> None:
    from study.metrics.ensemble import DEFAULT_MEMBERS

    assert list(composed(["metric=ensemble"]).metric.members) == list(DEFAULT_MEMBERS)
