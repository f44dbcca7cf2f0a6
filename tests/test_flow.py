"""The flow-matching policy (`policy=diffusion`): it learns, its samples come from the job seed, and it
runs with a receding horizon."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from study.data.defects import DefectParams, RegimeConfig, make_dataset
from study.data.demos import Demo
from study.evaluate import EvalConfig, RecedingExecutor, controller, eval_episodes, evaluate
from study.learn.batched import train_policy
from study.learn.flow import FlowPolicy, time_features
from study.learn.policy import FLOW, PolicyConfig
from study.learn.windows import make_windows
from study.pipeline.run import build_spec
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

SIM = SimConfig(gripper="rigid")
# policy=diffusion (a sample-predicting flow, receding horizon) at smoke size; lr 3e-3 learns in 200 steps.
FLOW_SMOKE = PolicyConfig(
    objective=FLOW,
    flow_target="sample",
    chunk=10,
    action_steps=5,
    hidden=64,
    batch_size=128,
    steps=200,
    lr=3e-3,
)


@pytest.fixture(scope="module")
def demos() -> list[Demo]:
    return list(
        make_dataset(RegimeConfig("clean", [], 0.0), DefectParams(), NumpyTestbed(SIM), 24, seed=5).demos
    )


@pytest.fixture(scope="module")
def trained(demos: list[Demo]):
    return train_policy(demos, FLOW_SMOKE, seed=0)


def test_policy_diffusion_composes_the_flow_learner(compose, tmp_path) -> None:
    spec = build_spec(compose("policy=diffusion", "scale=smoke"), tmp_path)
    policy = spec.policy
    assert (policy.objective, policy.chunk, policy.action_steps, policy.denoise_steps) == (FLOW, 10, 5, 10)
    assert policy.flow_target == "sample"
    assert policy.steps == 60 and policy.hidden == 64  # the smoke scale's sizes still apply
    default = build_spec(compose("scale=smoke"), tmp_path).policy
    assert default.objective == "regression" and default.action_steps == 0


def _sample_error(policy: FlowPolicy, demos: list[Demo]) -> float:
    """Mean absolute error of one sampled chunk against the demo's own next actions, in units of each
    action channel's std."""
    windows = make_windows(demos, policy.history, policy.chunk)
    noise = np.random.default_rng(0).standard_normal(windows.targets.shape)
    error = (policy.sample(windows.frames, noise) - windows.targets) / policy.act_norm.std.numpy()
    return float(np.abs(error)[windows.mask].mean())


def test_the_flow_policy_trains_its_loss_falls_and_its_samples_near_the_demos(demos, trained) -> None:
    assert trained.losses[-20:].mean() < 0.8 * trained.losses[:20].mean()
    assert np.all(np.isfinite(trained.losses))
    untrained = train_policy(demos, dataclasses.replace(FLOW_SMOKE, steps=1, lr=1e-12), seed=0)
    assert _sample_error(trained.policy, demos) < 0.7 * _sample_error(untrained.policy, demos)


def test_sampling_noise_comes_from_the_job_seed(trained) -> None:
    env = NumpyTestbed(SIM)
    episodes = eval_episodes(env, seed=1, n_episodes=4, config=EvalConfig())
    first = evaluate(env, controller(trained.policy, seed=3), *episodes)
    again = evaluate(env, controller(trained.policy, seed=3), *episodes)
    other = evaluate(env, controller(trained.policy, seed=4), *episodes)
    np.testing.assert_array_equal(first.actions, again.actions)
    assert not np.array_equal(first.actions, other.actions)
    # episode i draws from its own stream: the first two of four run as the two alone
    head = evaluate(env, controller(trained.policy, seed=3), episodes[0][:2], episodes[1][:2])
    np.testing.assert_allclose(head.actions, first.actions[:2], atol=1e-5)  # fp32 rounding by batch size


def test_samples_spread_where_the_demos_disagree(trained, demos) -> None:
    """Different noise gives different chunks (a sampler, not a regression in disguise)."""
    frames = make_windows(demos[:1], 1, 10).frames[:8]
    rng = np.random.default_rng(1)
    a = trained.policy.sample(frames, rng.standard_normal((8, 10, 7)))
    b = trained.policy.sample(frames, rng.standard_normal((8, 10, 7)))
    assert not np.allclose(a, b)


def test_the_receding_executor_runs_each_chunk_open_loop() -> None:
    calls, resets = [], []

    def predict(frames: np.ndarray) -> np.ndarray:
        q = len(calls)
        calls.append(frames.copy())
        return np.broadcast_to(10.0 * q + np.arange(4)[None, :, None], (2, 4, 1)).copy()

    predict.reset = resets.append  # type: ignore[attr-defined]  # as a sampler's
    run = RecedingExecutor(predict, history=2, action_steps=2)
    run.reset(2)
    actions = [run(np.full((2, 1), float(t)))[0, 0] for t in range(5)]
    assert actions == [0.0, 1.0, 10.0, 11.0, 20.0]  # queried at steps 0, 2, 4; its first two actions each
    np.testing.assert_array_equal(calls[1][0, :, 0], [1, 2])
    assert resets == [2]
    run.reset(2)
    assert run(np.full((2, 1), 9.0))[0, 0] == 30.0 and calls[-1][0, 0, 0] == 9.0


def test_time_features_tell_flow_times_apart() -> None:
    t = torch.linspace(0, 1, 101)
    features = time_features(t, 16)
    assert features.shape == (101, 16)
    gaps = torch.cdist(features, features) + torch.eye(101)
    assert float(gaps.min()) > 0.05  # 1% of the path apart is still distinguishable


@pytest.mark.parametrize(
    ("key", "values"),
    [
        ("tanh", {"objective": FLOW, "tanh": True}),
        ("action_steps", {"chunk": 4, "action_steps": 5}),
        ("time_features", {"time_features": 5}),
        ("objective", {"objective": "ddpm"}),
        ("denoise_steps", {"denoise_steps": 0}),
    ],
)
def test_bad_flow_values_are_rejected(key: str, values: dict) -> None:
    with pytest.raises(ValueError, match=f"policy.{key}"):
        PolicyConfig(**values)


def test_the_flow_learner_trains_in_bf16_with_fp32_master_weights(demos: list[Demo]) -> None:
    short = dataclasses.replace(FLOW_SMOKE, steps=60)
    fp32 = train_policy(demos, dataclasses.replace(short, precision="fp32"), seed=0)
    bf16 = train_policy(demos, dataclasses.replace(short, precision="bf16"), seed=0)
    weight = bf16.policy.net[0].weight
    assert weight.dtype == torch.float32 and not torch.equal(weight, fp32.policy.net[0].weight)
    assert np.isfinite(bf16.losses).all()
    assert abs(bf16.losses[-10:].mean() - fp32.losses[-10:].mean()) < 0.1 * fp32.losses[-10:].mean()
