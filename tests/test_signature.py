"""The early-release signature, the carry command and the release-region command, on scripted
rollouts whose gripper is known, and in a job's result.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from study.data.defects import DefectParams
from study.evaluate import (
    EvalConfig,
    carry_command,
    eval_episodes,
    evaluate,
    release_region_command,
    release_signature,
)
from study.pipeline import layout
from study.sim.expert import Phase
from study.testbed import NumpyTestbed

from .conftest import cli
from .test_outcomes import SIM, ObservingExpert

TESTBED = NumpyTestbed(SIM)


class GripperFault(ObservingExpert):
    """The observing expert with a gripper command of its own while carrying."""

    def __init__(self, fault: str) -> None:
        super().__init__("none")
        self.gripper_fault = fault

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        action = super().__call__(obs)
        carrying = self.expert.phase == Phase.CARRY
        near_goal = np.linalg.norm(obs[:, :2] - np.asarray(SIM.goal), axis=1) < 0.8 * SIM.goal_radius
        if self.gripper_fault == "sag":  # an averaged command: lower, yet above the release threshold
            action[(self.expert.phase >= Phase.LIFT) & (self.expert.phase <= Phase.PLACE), 6] = 0.8
        elif self.gripper_fault == "open_over_goal":  # lets go in the air, but above the goal disc
            action[carrying & near_goal, 6] = 0.0
        elif self.gripper_fault == "sag_at_release":  # averaged only where the releasing demos open
            in_band = np.abs(obs[:, 0] - DEFECTS.release_x) <= DEFECTS.release_jitter
            action[carrying & in_band, 6] = 0.8
        return action


DEFECTS = DefectParams()  # the early-release band: x = 5 cm +- 1 cm


def _rollouts(policy):
    env = TESTBED
    return evaluate(env, policy, *eval_episodes(env, seed=0, n_episodes=20, config=EvalConfig()))


def test_an_early_release_has_the_signature_and_a_clean_expert_has_none() -> None:
    early = _rollouts(ObservingExpert("drop"))  # opens as it crosses x = 5 cm, 10 cm short of the goal
    assert release_signature(early, TESTBED).all()
    clean = _rollouts(ObservingExpert("none"))
    assert clean.success_rate == 1.0 and not release_signature(clean, TESTBED).any()
    assert carry_command(clean, TESTBED) == pytest.approx(1.0)  # the expert holds the command closed
    assert release_region_command(clean, TESTBED, DEFECTS) == pytest.approx(1.0)


def test_a_sagging_command_is_no_release_and_the_carry_command_shows_it() -> None:
    sag = _rollouts(GripperFault("sag"))
    assert not release_signature(sag, TESTBED).any() and sag.success_rate == 1.0  # the fingers still hold
    assert carry_command(sag, TESTBED) == pytest.approx(0.8)
    assert release_region_command(sag, TESTBED, DEFECTS) == pytest.approx(0.8)


def test_a_sag_in_the_release_band_shows_there_and_barely_in_the_whole_carry() -> None:
    local = _rollouts(GripperFault("sag_at_release"))
    assert not release_signature(local, TESTBED).any() and local.success_rate == 1.0
    assert release_region_command(local, TESTBED, DEFECTS) == pytest.approx(0.8, abs=0.02)
    assert carry_command(local, TESTBED) > 0.9  # the band is a few of the carry's steps
    elsewhere = DefectParams(release_x=-0.5)  # a band the carry never crosses: nothing measured
    assert release_region_command(local, TESTBED, elsewhere) is None


def test_letting_go_over_the_goal_or_never_is_no_early_release() -> None:
    over_goal = _rollouts(GripperFault("open_over_goal"))
    assert (over_goal.outcomes() != "never_grasped").all()
    assert not release_signature(over_goal, TESTBED).any()
    assert not release_signature(_rollouts(ObservingExpert("never_release")), TESTBED).any()
    idle = _rollouts(ObservingExpert("idle"))  # never grasps: no carry, no carry command
    assert not release_signature(idle, TESTBED).any() and carry_command(idle, TESTBED) is None
    assert release_region_command(idle, TESTBED, DEFECTS) is None


def test_a_diffusion_smoke_job_writes_the_mechanism_keys(tmp_path: Path) -> None:
    outputs = tmp_path / "outputs"
    args = ["policy=diffusion", "scale=smoke", "rerun=off", "regime=structural", "metric=none"]
    done = cli("study.run", *args, f"paths.outputs={outputs}")
    assert done.returncode == 0, done.stderr[-2000:]
    folder = layout.job_dir(outputs, "smoke", "structural", "none", 42, "policy=diffusion")
    result = json.loads((folder / "result.json").read_text())
    assert 0.0 <= result["release_signature_share"] <= 1.0
    assert result["carry_gripper_command"] is None or 0.0 <= result["carry_gripper_command"] <= 1.0
    assert result["release_region_command"] is None or 0.0 <= result["release_region_command"] <= 1.0
    assert result["success_rate"] is not None and result["failure_modes"]  # nothing renamed beside them
