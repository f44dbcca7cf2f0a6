"""Stacked training: a policy trained beside others is the policy trained alone, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from torch import nn

from study.data.defects import DefectParams, make_dataset
from study.data.demos import Dataset
from study.learn.batched import StackedNet, train_policies, train_policy
from study.learn.policy import PolicyConfig
from study.learn.precision import resolve_precision
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

from .conftest import SUBTLE

# The paper's layer sizes and batch (the kernels must be the real ones); few steps, but two check blocks.
CONFIG = {"steps": 105, "warmup_steps": 10}
CHUNK = {"chunk": 10}  # the default learner (conf/policy/chunk.yaml): a 256 -> 70 output layer
# policy=diffusion (conf/policy/diffusion.yaml): a 97-wide input, fresh noise each step
FLOW = {"objective": "flow", "flow_target": "sample", "action_steps": 5, **CHUNK}
# Every other learner option, each through the stack: history frames with tanh, the EMA, the held-out
# checkpoint (evaluated twice within the 105 steps and at the last one).
OPTIONS = {
    "history_tanh": {"history": 4, "tanh": True, **CHUNK},
    "ema": {"ema_decay": 0.9, **CHUNK},
    "holdout": {"holdout": 0.2, "eval_every": 40, **CHUNK},
    "flow_velocity_ema": {"ema_decay": 0.9, **FLOW, "flow_target": "velocity"},
    "flow_holdout": {"holdout": 0.2, "eval_every": 40, **FLOW},
}


@pytest.fixture(scope="module")
def pool() -> Dataset:
    return make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 60, seed=11)


def _sets(pool: Dataset) -> list:
    ids = pool.ids
    return [pool.by_id(ids[:20]), pool.by_id(ids[15:45]), pool.by_id(ids[40:60])]  # three sizes


def _same(a, b) -> bool:
    sa, sb = a.policy.state_dict(), b.policy.state_dict()
    weights = sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)
    selection = a.selected_step == b.selected_step and np.array_equal(a.val_losses, b.val_losses)
    return weights and selection and np.array_equal(a.losses, b.losses)


LEARNERS = {"mlp": {}, "chunk": CHUNK, "flow": FLOW}
NATIVE = resolve_precision("auto")  # what auto measured fastest on this CPU
CONVERTED = "fp32" if NATIVE == "bf16" else "bf16"  # the other one (bf16 converted: ~11x slower on AVX2)
# Every learner on this CPU's native precision; on the other, the study's two learners (the
# paper-literal MLP differs from the default only in its widths).
CASES = [(NATIVE, name) for name in LEARNERS] + [(CONVERTED, "chunk"), (CONVERTED, "flow")]


@pytest.mark.parametrize(("precision", "learner"), CASES, ids=[f"{p}-{n}" for p, n in CASES])
def test_a_stacked_policy_is_the_lone_policy(pool: Dataset, precision: str, learner: str) -> None:
    slow = precision == CONVERTED
    # On the converted precision (no study job trains in it on this CPU) a stack of two against the
    # first policy alone, on 128-row batches: the production shapes are the native precision's.
    config = PolicyConfig(
        precision=precision, **CONFIG, **LEARNERS[learner], **({"batch_size": 128} if slow else {})
    )
    sets, seeds = _sets(pool), [3, 1, 4]
    if slow:
        sets, seeds = sets[:2], seeds[:2]
    stacked = train_policies(sets, config, seeds)
    lone = 1 if slow else len(sets)
    alone = [train_policy(demos, config, seed) for demos, seed in zip(sets[:lone], seeds[:lone], strict=True)]
    assert all(_same(s, a) for s, a in zip(stacked, alone, strict=False))
    assert stacked[0].group_size == len(sets) and alone[0].group_size == 1
    assert not torch.equal(stacked[0].policy.net[0].weight, stacked[1].policy.net[0].weight)
    if not slow:  # stack-mates and their order do not matter either
        assert _same(train_policies([sets[2], sets[0]], config, [seeds[2], seeds[0]])[1], stacked[0])


@pytest.mark.parametrize("option", list(OPTIONS))
def test_every_learner_option_trains_in_the_stack_as_alone(pool: Dataset, option: str) -> None:
    config = PolicyConfig(precision="auto", **CONFIG, **OPTIONS[option])  # this CPU's native path
    sets, seeds = _sets(pool)[:2], [3, 1]
    stacked = train_policies(sets, config, seeds)
    alone = [train_policy(demos, config, seed) for demos, seed in zip(sets, seeds, strict=True)]
    assert all(_same(s, a) for s, a in zip(stacked, alone, strict=True))
    if option.endswith("holdout"):  # each policy has its own split and checkpoints: 40, 80 and the last step
        assert [len(s.val_losses) for s in stacked] == [3, 3]
        assert {s.selected_step for s in stacked} <= {40, 80, 105}
        assert not np.array_equal(stacked[0].val_losses, stacked[1].val_losses)


def test_a_policy_with_fewer_samples_than_a_batch_trains_in_its_own_stack(pool: Dataset) -> None:
    config = PolicyConfig(batch_size=1500, precision="auto", steps=20, warmup_steps=3)
    small, big = pool.by_id(pool.ids[:10]), pool.by_id(pool.ids[:30])  # < and > 1500 samples
    assert sum(d.length for d in small) < 1500 < sum(d.length for d in big)
    stacked = train_policies([small, big], config, [0, 0])
    assert _same(stacked[0], train_policy(small, config, 0))
    assert _same(stacked[1], train_policy(big, config, 0))


def test_a_diverging_policy_fails_alone_and_its_stack_mates_finish(pool: Dataset) -> None:
    config = PolicyConfig(precision="auto", **CONFIG)
    good = pool.by_id(pool.ids[:20])
    broken = pool.by_id(pool.ids[20:40])
    observations = broken[0].observations.copy()
    observations[5, 0] = np.nan  # a NaN in the data: this policy's loss is NaN from step 0
    broken[0] = dataclasses.replace(broken[0], observations=observations)
    progress: list[int] = []
    outcomes = train_policies([good, broken], config, [0, 1], on_progress=progress.append)
    assert isinstance(outcomes[1], FloatingPointError) and "step 0" in str(outcomes[1])
    assert "policy.lr" in str(outcomes[1])
    assert _same(outcomes[0], train_policy(good, config, 0))
    assert sum(progress) == 2 * config.steps


def test_the_stack_computes_each_policys_network() -> None:
    torch.manual_seed(0)
    nets = [nn.Sequential(nn.Linear(5, 8), nn.ReLU(), nn.Linear(8, 3), nn.Tanh()) for _ in range(3)]
    stack = StackedNet(nets)
    x = torch.randn(3, 16, 5)
    out = stack.forward(stack.flat, x)
    for k, net in enumerate(nets):
        torch.testing.assert_close(out[k], net(x[k]), rtol=1e-5, atol=1e-6)
    stack.flat.data.mul_(2.0)  # training moves the flat buffer; write_back puts it in the modules
    stack.write_back(nets)
    torch.testing.assert_close(stack.forward(stack.flat, x)[1], nets[1](x[1]), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("requires_grad", [False, True], ids=["input", "input-with-grad"])
def test_the_stack_leaves_its_input_alone_and_backpropagates_as_its_modules(requires_grad: bool) -> None:
    """The in-place ReLU after a stacked Linear: never on the caller's input (here a ReLU comes
    first), and the gradients are autograd's through the modules themselves."""
    torch.manual_seed(0)
    nets = [nn.Sequential(nn.ReLU(), nn.Linear(5, 8), nn.ReLU(), nn.Linear(8, 3)) for _ in range(3)]
    stack = StackedNet(nets)
    x = torch.randn(3, 16, 5, requires_grad=requires_grad)
    given = x.detach().clone()
    flat = stack.flat.requires_grad_()
    stack.forward(flat, x).square().sum().backward()
    assert torch.equal(x.detach(), given)
    grads = stack.views(flat.grad)
    for k, net in enumerate(nets):
        xk = given[k].clone().requires_grad_(requires_grad)
        net(xk).square().sum().backward()
        linears = [m for m in net if isinstance(m, nn.Linear)]
        for i, linear in enumerate(linears):
            torch.testing.assert_close(grads[2 * i][k], linear.weight.grad.T, rtol=1e-5, atol=1e-6)
            torch.testing.assert_close(grads[2 * i + 1][k, 0], linear.bias.grad, rtol=1e-5, atol=1e-6)
        if requires_grad:
            torch.testing.assert_close(x.grad[k], xk.grad, rtol=1e-5, atol=1e-6)


def test_layers_the_stack_cannot_batch_are_named() -> None:
    with pytest.raises(ValueError, match="LayerNorm"):
        StackedNet([nn.Sequential(nn.Linear(4, 4), nn.LayerNorm(4))])
    with pytest.raises(ValueError, match="one architecture"):
        StackedNet([nn.Sequential(nn.Linear(4, 4)), nn.Sequential(nn.Linear(4, 5))])
