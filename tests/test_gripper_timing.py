"""metric=gripper_timing against an independent count, on hand-made profiles and scripted demos."""

from __future__ import annotations

import numpy as np
import pytest

from study.checks import ConfigError
from study.data.defects import DefectParams, make_dataset
from study.data.demos import DemoView
from study.metrics import DETECTORS, METRICS, family_of
from study.metrics.ensemble import Ensemble
from study.metrics.gripper_timing import GripperTiming, release_share
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed, TestbedConfig, make_testbed
from study.testbed.registry import GripperColumns

from .conftest import STRUCTURAL


def _first_reopening(closure: list[float], threshold: float) -> float:
    """The definition, step by step: open, then closed, then open again; 1.0 if that never happens."""
    was_open, closed_at = False, None
    for t, c in enumerate(closure):
        if c < threshold:
            if closed_at is not None:
                return t / len(closure)
            was_open = True
        elif was_open and closed_at is None:
            closed_at = t
    return 1.0


@pytest.mark.parametrize(
    ("profile", "expected"),
    [
        ([0.0] * 50, 1.0),  # never closes
        ([0.0] * 10 + [0.75] * 20 + [0.0] * 20, 30 / 50),  # grasps at 10, lets go at 30
        ([1.0] + [0.0] * 9 + [0.52] * 30 + [0.0] * 10, 40 / 50),  # Fetch: closed at reset, opened first
        ([0.0] * 5 + [0.75] * 45, 1.0),  # never lets go
        ([0.0] * 5 + [0.75] * 5 + [0.0] * 5 + [0.75] * 5 + [0.0] * 5, 10 / 25),  # reopens twice: the first
        ([1.0] * 20, 1.0),  # never open at all
    ],
)
def test_the_score_is_the_first_reopening_after_a_grasp(profile: list[float], expected: float) -> None:
    assert release_share(np.array(profile), 0.25) == pytest.approx(expected)
    assert _first_reopening(profile, 0.25) == pytest.approx(expected)


def test_on_scripted_demos_early_releases_let_go_before_every_clean_demo() -> None:
    pool = make_dataset(STRUCTURAL, DefectParams(), NumpyTestbed(SimConfig(gripper="rigid")), 40, seed=1)
    for signal, column in (("state", 6), ("action", 6)):
        scores = GripperTiming(signal=signal).score(pool.views())
        expected = [_first_reopening(list(getattr(d, f"{signal}s")[:, column]), 0.25) for d in pool.demos]
        assert np.allclose(scores, expected)
        clean = pool.labels.is_clean(pool.ids)
        assert scores[~clean].max() < scores[clean].min()
        for demo, score in zip(pool.demos, scores, strict=True):  # the release is where the label puts it
            label = pool.labels[demo.demo_id]
            if not label.is_clean:
                assert label.start <= score * demo.length <= label.start + 4  # the fingers open in 3 steps


def test_a_command_whose_open_end_is_high_is_mapped_to_a_closure() -> None:
    """Fetch: +1 opens, -1 closes (column 3 of 4)."""
    actions = np.zeros((10, 4))
    actions[:, 3] = [1, 1, -1, -1, -1, -1, -1, 1, 1, 1]
    view = DemoView(np.zeros((10, 10)), actions)
    metric = GripperTiming(signal="action", action_column=3, action_open=1.0, action_closed=-1.0)
    assert metric.score([view])[0] == pytest.approx(0.7)
    with pytest.raises(ValueError, match="metric.action_column=6 is out of range for actions with 4 columns"):
        GripperTiming(signal="action").score([view])


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"signal": "command"}, "metric.signal"),
        ({"open_threshold": 1.5}, "metric.open_threshold"),
        ({"state_column": True}, "metric.state_column"),
        ({"action_open": 1.0}, "metric.action_closed"),
    ],
)
def test_bad_options_name_their_key(options: dict, key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        GripperTiming(**options)


def test_it_is_a_registered_structural_detector_an_ensemble_can_combine() -> None:
    assert "gripper_timing" in DETECTORS and family_of("gripper_timing") == "structural-aware"
    assert METRICS["gripper_timing"] is GripperTiming
    timing = Ensemble(members=["smoothness", "gripper_timing"], weights=[0.5, 0.5], combine="weighted_raw")
    pool = make_dataset(STRUCTURAL, DefectParams(), NumpyTestbed(SimConfig()), 20, seed=2)
    views = pool.views()
    parts = [m.score(views) for m in timing.member_metrics]
    assert np.allclose(timing.score(views), 0.5 * parts[0] + 0.5 * parts[1])
    with pytest.raises(ConfigError, match="metric.members"):
        Ensemble(members=["smoothness", "demo_score"])  # it rolls policies out: not a member


def test_the_testbeds_gripper_columns_are_checked_against_its_layout() -> None:
    assert make_testbed(TestbedConfig(), SimConfig()).layout.gripper == 6
    with pytest.raises(ConfigError, match="testbed.gripper=.* does not match the numpy testbed's layout"):
        make_testbed(TestbedConfig(gripper=GripperColumns(state_column=3)), SimConfig())
