"""Behaviour cloning and closed-loop evaluation."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from study.checks import ConfigError
from study.data.defects import DefectParams, make_dataset
from study.data.demos import Dataset
from study.evaluate import EvalConfig, eval_episodes, evaluate
from study.learn.batched import train_policy
from study.learn.policy import PolicyConfig
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

from .conftest import STRUCTURAL

PAPER = PolicyConfig(
    chunk=1
)  # the protocol's training (one action per query): BC needs it to get off the floor
FAST = PolicyConfig(steps=300)


def _demos(pool: Dataset, clean: bool, n: int):
    ids = [i for i in pool.ids if pool.labels[i].is_clean == clean][:n]
    return pool.by_id(ids)


@pytest.fixture(scope="module")
def pool() -> Dataset:
    return make_dataset(
        STRUCTURAL, DefectParams(), NumpyTestbed(SimConfig()), 250, seed=8
    )  # 150 clean, 100 released


@pytest.fixture(scope="module")
def clean_policy(pool: Dataset):
    return train_policy(_demos(pool, True, 150), PAPER, seed=0)


def test_clean_demos_clearly_beat_early_release_demos(pool: Dataset, clean_policy) -> None:
    env = NumpyTestbed(SimConfig())
    episodes = eval_episodes(env, seed=1, n_episodes=50, config=EvalConfig())
    released = train_policy(_demos(pool, False, 100), PAPER, seed=0)
    clean_rate = evaluate(env, clean_policy.policy.act, *episodes).success_rate
    release_rate = evaluate(env, released.policy.act, *episodes).success_rate
    assert clean_rate >= release_rate + 0.3, (clean_rate, release_rate)


def test_same_seed_same_weights_and_success(pool: Dataset) -> None:
    env = NumpyTestbed(SimConfig())
    episodes = eval_episodes(env, seed=2, n_episodes=10, config=EvalConfig())
    first, again = (train_policy(_demos(pool, True, 30), FAST, seed=0) for _ in range(2))
    for a, b in zip(first.policy.state_dict().values(), again.policy.state_dict().values(), strict=True):
        assert torch.equal(a, b)
    np.testing.assert_array_equal(
        evaluate(env, first.policy.act, *episodes).states, evaluate(env, again.policy.act, *episodes).states
    )
    other = train_policy(_demos(pool, True, 30), FAST, seed=1)
    assert not torch.equal(other.policy.net[0].weight, first.policy.net[0].weight)


def test_batched_and_one_at_a_time_rollouts_agree(clean_policy) -> None:
    env = NumpyTestbed(SimConfig())
    xy, noise = eval_episodes(env, seed=3, n_episodes=12, config=EvalConfig())
    batched = evaluate(env, clean_policy.policy.act, xy, noise)
    for i in range(12):
        single = evaluate(env, clean_policy.policy.act, xy[i : i + 1], noise[i : i + 1])
        assert single.success[0] == batched.success[i]
        np.testing.assert_allclose(single.states[0], batched.states[i], atol=1e-4)  # float32 rounding


def test_evaluation_episodes_do_not_depend_on_batch_size() -> None:
    env = NumpyTestbed(SimConfig())
    xy5, noise5 = eval_episodes(env, seed=9, n_episodes=5, config=EvalConfig())
    xy50, noise50 = eval_episodes(env, seed=9, n_episodes=50, config=EvalConfig())
    np.testing.assert_array_equal(xy5, xy50[:5])
    np.testing.assert_array_equal(noise5, noise50[:5])
    assert not np.allclose(eval_episodes(env, seed=10, n_episodes=5, config=EvalConfig())[0], xy5)


def test_evaluation_episodes_come_from_the_configured_seed_range() -> None:
    env = NumpyTestbed(SimConfig())
    default = eval_episodes(env, seed=9, n_episodes=5, config=EvalConfig())
    moved = eval_episodes(env, seed=9, n_episodes=5, config=EvalConfig(seed_offset=7))
    assert not np.allclose(moved[0], default[0]) and not np.allclose(moved[1], default[1])
    with pytest.raises(ConfigError, match=r"evaluation\.seed_offset=-1"):
        EvalConfig(seed_offset=-1)


def test_normalisation_comes_from_the_training_set(pool: Dataset, clean_policy) -> None:
    obs = np.concatenate([d.observations for d in _demos(pool, True, 150)])
    np.testing.assert_allclose(clean_policy.policy.obs_norm.mean.numpy(), obs.mean(0), rtol=1e-5, atol=1e-6)


def test_a_diverging_loss_names_the_learning_rate(pool: Dataset) -> None:
    with pytest.raises(FloatingPointError, match="policy.lr"):
        train_policy(_demos(pool, True, 10), PolicyConfig(steps=50, lr=1e12, warmup_steps=1), seed=0)


def test_bad_policy_values_are_rejected() -> None:
    with pytest.raises(ValueError, match="policy.steps"):
        PolicyConfig(steps=0)
    with pytest.raises(ValueError, match="policy.lr"):
        PolicyConfig(lr=-1.0)
