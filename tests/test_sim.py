"""The simulator and the scripted expert."""

from __future__ import annotations

import numpy as np
import pytest

from study.data.defects import Plan, run_expert
from study.sim.env import ACTION_DIM, OBS_DIM, STATE_DIM, PickPlaceEnv, SimConfig
from study.testbed import NumpyTestbed


def test_expert_succeeds_on_1000_episodes() -> None:
    env = NumpyTestbed(SimConfig())
    episodes = run_expert(env, np.random.default_rng(0), Plan.clean(1000, env.horizon, 7))
    assert episodes.success.mean() >= 0.99


def test_shapes_and_observation_noise() -> None:
    env = NumpyTestbed(SimConfig())
    ep = run_expert(env, np.random.default_rng(1), Plan.clean(300, env.horizon, 7))
    assert ep.states.shape == (300, 100, STATE_DIM)
    assert ep.observations.shape == (300, 100, OBS_DIM)
    assert ep.actions.shape == (300, 100, ACTION_DIM)
    error = ep.observations[:, :, 7:10] - ep.states[:, :, 7:10]
    assert error.std() == pytest.approx(0.03, rel=0.03)
    assert abs(error.mean()) < 0.001
    # time index runs 0 .. (T-1)/T and proprioception is observed exactly
    np.testing.assert_allclose(ep.observations[0, :, 10], np.arange(100) / 100)
    np.testing.assert_array_equal(ep.observations[:, :, :7], ep.states[:, :, :7])


def test_step_is_batched_and_rowwise_independent() -> None:
    env = PickPlaceEnv(SimConfig())
    xy = env.sample_objects(np.random.default_rng(2), 8)
    state = env.reset(xy)
    action = np.random.default_rng(3).normal(0, 0.05, (8, ACTION_DIM))
    batched = env.step(state, action)
    for b in range(8):
        single = env.step(env.reset(xy[b : b + 1]), action[b : b + 1])
        np.testing.assert_allclose(single.ee_pos[0], batched.ee_pos[b])


def test_actions_and_workspace_are_clipped() -> None:
    env = PickPlaceEnv(SimConfig())
    state = env.reset(np.zeros((1, 2)))
    for _ in range(50):
        state = env.step(state, np.array([[1.0, 1.0, 1.0, 5.0, 5.0, 5.0, 3.0]]))
    assert np.all(state.ee_pos <= np.asarray(env.config.workspace_high) + 1e-12)
    assert state.gripper[0] == 1.0
    moved = env.step(env.reset(np.zeros((1, 2))), np.array([[1.0, 0, 0, 0, 0, 0, 0]]))
    assert moved.ee_pos[0, 0] == pytest.approx(env.config.max_translation)


def test_released_block_falls_and_rests_on_table() -> None:
    env = PickPlaceEnv(SimConfig())
    state = env.reset(np.array([[0.0, 0.0]]))
    down = np.array([[0, 0, -0.02, 0, 0, 0, 0.0]])
    for _ in range(10):  # hover 20 cm -> reach the block
        state = env.step(state, down)
    for _ in range(4):
        state = env.step(state, np.array([[0, 0, 0, 0, 0, 0, 1.0]]))
    assert state.grasped[0]
    for _ in range(6):
        state = env.step(state, np.array([[0, 0, 0.02, 0, 0, 0, 1.0]]))
    assert state.object_pos[0, 2] > 0.1
    for _ in range(10):
        state = env.step(state, np.array([[0, 0, 0, 0, 0, 0, 0.0]]))
    assert not state.grasped[0]
    assert state.object_pos[0, 2] == pytest.approx(env.config.object_half_height)


@pytest.mark.parametrize(
    ("key", "value"), [("horizon", 0), ("obs_noise", -0.1), ("dt", 0.0), ("contact_closure", 1.5)]
)
def test_bad_sim_values_are_rejected(key: str, value: float) -> None:
    with pytest.raises(ValueError, match=f"sim.{key}"):
        SimConfig(**{key: value})
