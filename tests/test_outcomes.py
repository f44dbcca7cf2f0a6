"""The large evaluation and its failure modes: scripted policies whose failure is known."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from study.data.defects import DefectParams
from study.evaluate import (
    FAILURE_MODES,
    SUCCESS,
    EvalConfig,
    eval_episodes,
    evaluate,
    failure_shares,
    outcomes,
)
from study.learn.curation import CurationConfig
from study.learn.policy import PolicyConfig
from study.pipeline.config import ScaleConfig
from study.pipeline.job import JobSpec, run_job
from study.pipeline.result import JobResult
from study.recording import RerunConfig
from study.sim.env import SimConfig, SimState
from study.sim.expert import Phase, ScriptedExpert
from study.testbed import NumpyTestbed
from study.validate.grid import regime_of

SIM = SimConfig(gripper="rigid", obs_noise=0.0)  # exact observations: the scripted policy reads them


class ObservingExpert:
    """The scripted expert acting from observations alone, with one way to go wrong."""

    def __init__(self, fault: str, goal: tuple[float, float] = SIM.goal) -> None:
        self.fault, self.expert = fault, ScriptedExpert(SimConfig(gripper="rigid", goal=goal))

    def reset(self, batch: int) -> None:
        self.expert.reset(batch)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        ee, obj = obs[:, :3], obs[:, 7:10]
        held = (obs[:, 6] >= SIM.contact_closure) & (np.linalg.norm(obj - ee, axis=1) < 1e-9)
        state = SimState(ee, obs[:, 3:6], obs[:, 6], obj, np.zeros(len(obs)), held)
        action = self.expert.act(state)
        phase = self.expert.phase
        if self.fault == "never_release":
            action[phase >= Phase.GRASP, 6] = 1.0
        elif self.fault == "drop":
            action[(phase == Phase.CARRY) & (ee[:, 0] >= 0.05), 6] = 0.0
        elif self.fault == "idle":
            action[:] = 0.0
        return action


@pytest.mark.parametrize(
    ("policy", "expected"),
    [
        (ObservingExpert("none"), SUCCESS),
        (ObservingExpert("idle"), "never_grasped"),
        (ObservingExpert("drop"), "dropped_in_carry"),
        (ObservingExpert("never_release"), "held_at_end"),
        (ObservingExpert("none", goal=(0.15, 0.13)), "released_off_goal"),  # sets it down 13 cm off
    ],
)
def test_each_scripted_failure_is_named(policy: ObservingExpert, expected: str) -> None:
    env = NumpyTestbed(SIM)
    rollouts = evaluate(env, policy, *eval_episodes(env, seed=0, n_episodes=20, config=EvalConfig()))
    names = rollouts.outcomes()
    assert np.mean(names == expected) >= 0.95, dict(zip(*np.unique(names, return_counts=True), strict=True))
    shares = rollouts.failure_shares()
    assert set(shares) == set(FAILURE_MODES)
    assert sum(shares.values()) + rollouts.success_rate == pytest.approx(1.0)


def test_the_last_release_decides_and_success_overrides() -> None:
    rest = 0.02
    grasped = np.array(
        [
            [0, 1, 1, 0, 0, 1, 1],  # dropped, grasped again, still held at the end
            [0, 1, 1, 1, 0, 0, 0],  # let go 10 cm up: dropped
            [0, 1, 1, 1, 0, 0, 0],  # let go 1 cm up: set down off the goal
            [0, 0, 0, 0, 0, 0, 0],  # never held
            [0, 1, 1, 1, 0, 0, 0],  # let go at the goal: success whatever the height
        ],
        dtype=bool,
    )
    height = np.full(grasped.shape, rest)
    height[1, 1:4] = 0.12
    height[2, 1:4] = 0.03
    height[4, 1:4] = 0.12
    success = np.array([False, False, False, False, True])
    names = outcomes(success, grasped, height, rest)
    assert list(names) == ["held_at_end", "dropped_in_carry", "released_off_goal", "never_grasped", SUCCESS]
    assert failure_shares(names) == {mode: 0.2 for mode in FAILURE_MODES}
    with pytest.raises(ValueError, match="outcomes need"):
        outcomes(success, grasped, height[:, :3], rest)


def test_a_job_writes_the_large_evaluation_under_its_own_keys(tmp_path: Path) -> None:
    spec = JobSpec(
        regime=regime_of("early_release"),
        metric_name="none",
        metric=None,
        seed=1,
        sim=SimConfig(gripper="rigid"),
        defects=DefectParams(),
        policy=PolicyConfig(steps=30, batch_size=128),
        scale=ScaleConfig(name="smoke", pool_size=30, n_train=10, n_rollouts=4, n_eval=12),
        curation=CurationConfig(),
        rerun=RerunConfig(mode="off"),
        out_dir=tmp_path / "job",
        cache_dir=tmp_path / "cache",
        config_hash="test",
    )
    result = run_job(spec)
    saved = JobResult.load(spec.out_dir / "result.json")
    assert saved.n_eval_large == 12 and saved.n_rollouts == 4 and len(saved.rollout_success) == 4
    assert set(saved.failure_modes) == set(FAILURE_MODES)
    assert sum(saved.failure_modes.values()) + saved.success_rate_large == pytest.approx(1.0)
    assert 0.0 <= saved.release_signature_share <= 1.0  # the mechanism measure, for a BC job too
    # the protocol's episodes are the first n_rollouts of the large set, run in the same batch
    env = NumpyTestbed(spec.sim)
    assert 12 * saved.success_rate_large >= sum(saved.rollout_success)
    first, large = eval_episodes(env, 1, 4, EvalConfig()), eval_episodes(env, 1, 12, EvalConfig())
    assert first[0] == pytest.approx(large[0][:4])
    row = result.row()
    assert {f"failure_{m}" for m in FAILURE_MODES} <= set(row) and "success_rate_large" in row


def test_n_eval_below_the_protocol_is_rejected() -> None:
    with pytest.raises(ValueError, match="scale.n_eval"):
        ScaleConfig(n_rollouts=50, n_eval=20)
