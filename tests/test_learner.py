"""The learner's options: history windows, action chunks with temporal ensembling, tanh, EMA,
the held-out checkpoint."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from study.data.defects import DefectParams, RegimeConfig, make_dataset
from study.data.demos import Demo
from study.evaluate import ChunkExecutor, EvalConfig, controller, eval_episodes, evaluate
from study.learn.batched import train_policy
from study.learn.policy import PolicyConfig
from study.learn.train import split_holdout
from study.learn.windows import demo_windows, make_windows
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

FAST = PolicyConfig(steps=100, batch_size=128, chunk=1)  # one action per query, as conf/policy/mlp.yaml


@pytest.fixture(scope="module")
def demos() -> list[Demo]:
    pool = make_dataset(
        RegimeConfig("clean", [], 0.0), DefectParams(), NumpyTestbed(SimConfig(gripper="rigid")), 24, seed=5
    )
    return list(pool.demos)


def _toy_demo(length: int) -> Demo:
    steps = np.arange(length, dtype=float)
    return Demo(
        "toy", np.zeros((length, 10)), np.repeat(steps[:, None], 11, 1), np.repeat(steps[:, None], 7, 1)
    )


def test_history_repeats_the_first_frame_and_chunks_mask_past_the_end() -> None:
    w = demo_windows(_toy_demo(5), history=3, chunk=4)
    assert w.frames.shape == (5, 3, 11) and w.targets.shape == (5, 4, 7)
    np.testing.assert_array_equal(w.frames[0, :, 0], [0, 0, 0])  # padded with the first frame
    np.testing.assert_array_equal(w.frames[3, :, 0], [1, 2, 3])  # the step itself last
    np.testing.assert_array_equal(w.targets[1, :, 0], [1, 2, 3, 4])
    np.testing.assert_array_equal(w.mask[3], [True, True, False, False])  # step 3: actions 3, 4 exist
    assert make_windows([_toy_demo(5), _toy_demo(2)], 1, 1).frames.shape == (7, 1, 11)


def test_temporal_ensembling_weighs_overlapping_chunks_as_act() -> None:
    """Query t predicts the value 10 t + k for step t + k; step t averages its predictions with
    weights exp(-m i), i = 0 for the oldest query."""
    m, chunk = 0.5, 3
    calls = []

    def predict(frames: np.ndarray) -> np.ndarray:
        t = len(calls)
        calls.append(frames.copy())
        return np.broadcast_to(10.0 * t + np.arange(chunk)[None, :, None], (2, chunk, 1)).copy()

    run = ChunkExecutor(predict, history=2, chunk=chunk, decay=m)
    run.reset(2)
    actions = [run(np.full((2, 1), float(t)))[0, 0] for t in range(4)]
    for t, got in enumerate(actions):
        queries = range(max(0, t - chunk + 1), t + 1)  # oldest first
        values = [10.0 * q + (t - q) for q in queries]
        weights = np.exp(-m * np.arange(len(values)))
        assert got == pytest.approx(np.dot(weights, values) / weights.sum())
    np.testing.assert_array_equal(calls[0][0, :, 0], [0, 0])  # history padded with the first frame
    np.testing.assert_array_equal(calls[3][0, :, 0], [2, 3])
    run.reset(2)  # a new episode forgets the old queue and frames
    assert run(np.full((2, 1), 7.0))[0, 0] == 40.0 and calls[-1][0, 0, 0] == 7.0


def test_a_one_step_policy_executes_as_its_plain_action(demos: list[Demo]) -> None:
    trained = train_policy(demos, FAST, seed=0)
    env = NumpyTestbed(SimConfig(gripper="rigid"))
    episodes = eval_episodes(env, seed=1, n_episodes=6, config=EvalConfig())
    plain = evaluate(env, trained.policy.act, *episodes)
    executed = evaluate(env, controller(trained.policy), *episodes)
    np.testing.assert_array_equal(plain.actions, executed.actions)


def test_a_chunking_history_policy_runs_batched_like_one_at_a_time(demos: list[Demo]) -> None:
    config = PolicyConfig(steps=60, batch_size=128, history=3, chunk=5)
    policy = train_policy(demos, config, seed=0).policy
    assert policy.predict(np.zeros((2, 3, 11))).shape == (2, 5, 7)
    env = NumpyTestbed(SimConfig(gripper="rigid"))
    xy, noise = eval_episodes(env, seed=2, n_episodes=4, config=EvalConfig())
    batched = evaluate(env, controller(policy), xy, noise)
    for i in range(4):
        single = evaluate(env, controller(policy), xy[i : i + 1], noise[i : i + 1])
        np.testing.assert_allclose(single.states[0], batched.states[i], atol=1e-4)


def test_tanh_outputs_stay_within_the_training_actions_range(demos: list[Demo]) -> None:
    actions = np.concatenate([d.actions for d in demos])
    bounded = train_policy(demos, PolicyConfig(steps=60, batch_size=128, tanh=True), seed=0).policy
    free = train_policy(demos, PolicyConfig(steps=60, batch_size=128), seed=0).policy
    # the range, widened to +-std_floor for a channel the demos hold constant (roll, pitch)
    low = (bounded.act_norm.mean - bounded.act_norm.std).numpy()
    high = (bounded.act_norm.mean + bounded.act_norm.std).numpy()
    moving = actions.max(0) - actions.min(0) > 2e-3
    np.testing.assert_allclose(low[moving], actions.min(0)[moving], atol=1e-6)
    np.testing.assert_allclose(high[moving], actions.max(0)[moving], atol=1e-6)
    wild = np.random.default_rng(0).normal(0, 50.0, (500, 1, 11))  # far outside any training input
    out = bounded.predict(wild)[:, 0]
    assert np.all(out >= low - 1e-6) and np.all(out <= high + 1e-6)
    unbounded = free.predict(wild)[:, 0]
    assert np.any(unbounded < low - 0.1) or np.any(unbounded > high + 0.1)


def test_ema_averages_weights_without_changing_the_optimisation(demos: list[Demo]) -> None:
    plain = train_policy(demos, FAST, seed=0)
    ema = train_policy(demos, PolicyConfig(steps=100, batch_size=128, ema_decay=0.9), seed=0)
    np.testing.assert_array_equal(plain.losses, ema.losses)  # same path, another read-out
    assert not torch.equal(plain.policy.net[0].weight, ema.policy.net[0].weight)
    # the EMA of the last ~10 iterates stays near the last weights, not near the initialisation
    torch.manual_seed(0)
    init = train_policy(demos, PolicyConfig(steps=1, warmup_steps=1, lr=1e-12), seed=0).policy
    gap_ema = (ema.policy.net[0].weight - plain.policy.net[0].weight).norm()
    gap_init = (init.net[0].weight - plain.policy.net[0].weight).norm()
    assert gap_ema < 0.5 * gap_init


def test_holdout_split_is_disjoint_seeded_and_sized() -> None:
    demos = [_toy_demo(3) for _ in range(40)]
    train, held = split_holdout(demos, 0.1, seed=3)
    assert (len(train), len(held)) == (36, 4)
    assert not {id(d) for d in train} & {id(d) for d in held}
    again = split_holdout(demos, 0.1, seed=3)[1]
    assert [id(d) for d in again] == [id(d) for d in held]
    assert [id(d) for d in split_holdout(demos, 0.1, seed=4)[1]] != [id(d) for d in held]
    with pytest.raises(ValueError, match="policy.holdout"):
        split_holdout(demos[:1], 0.4, seed=0)


def test_the_held_out_loss_picks_the_checkpoint(demos: list[Demo]) -> None:
    # lr this high over-fits 20 demos: the held-out loss turns up before the end
    config = PolicyConfig(steps=200, lr=3e-3, batch_size=128, holdout=0.2, eval_every=10)
    result = train_policy(demos, config, seed=0)
    assert len(result.val_losses) == 20
    best = int(np.argmin(result.val_losses))
    assert result.selected_step == config.eval_every * (best + 1)
    # the policy returned is that checkpoint: its held-out loss is the smallest one seen
    held = make_windows(split_holdout(demos, config.holdout, seed=0)[1], 1, 1)
    with torch.no_grad():
        target = result.policy.act_norm(torch.as_tensor(held.targets, dtype=torch.float32))
        loss = (result.policy(torch.as_tensor(held.frames, dtype=torch.float32)) - target).square().mean()
    assert float(loss) == pytest.approx(result.val_losses.min(), rel=1e-5)
    assert train_policy(demos, FAST, seed=0).selected_step == FAST.steps  # no split: the last step


@pytest.mark.parametrize(
    ("key", "value"),
    [("history", 0), ("chunk", 0), ("ema_decay", 1.0), ("holdout", 0.6), ("ensemble_decay", -1)],
)
def test_bad_learner_values_are_rejected(key: str, value: float) -> None:
    with pytest.raises(ValueError, match=f"policy.{key}"):
        PolicyConfig(**{key: value})
