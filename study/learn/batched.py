"""Several behaviour-cloning policies trained as one stacked model: K MLPs, one batched matmul per layer.

Each training step of one small MLP costs more in per-operation overhead than in
arithmetic, so K policies that share a learner (the same `PolicyConfig`) but not
their demos or seeds are stepped together: every Linear layer of the K networks
becomes one (K, in, out) weight applied with `baddbmm`, the K losses are summed
into one backward pass, and one fused AdamW step updates all K parameter sets.

The numbers of a policy do not depend on which others share its stack: each
policy's initial weights and batch order come from its own seed exactly as they
would alone, every operation acts on each policy's slice separately, and the
batched matmul computes a slice with the same kernel whatever K is (pinned by
`tests/test_batched.py`). `train_policy` is this path with K = 1, so a job gives
the same numbers alone, in a group, or under any launcher.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterator, Sequence

import numpy as np
import torch
from torch import nn

from study.data.demos import Demo
from study.learn.policy import MLPPolicy, PolicyConfig, TrainResult, _warmup_cosine, training_arrays
from study.learn.precision import compute_dtype

CHECK_EVERY = 100  # steps between the one host sync that checks the losses; a diverged run stops within it
ALIGN = 64  # floats: the flat parameter buffer is padded to a multiple, so the fused optimiser's vector
#             loop covers every element whatever K is, and a policy's update never lands in a scalar tail

Outcome = TrainResult | FloatingPointError  # a diverged policy fails alone; its stack-mates finish


class StackedNet:
    """K copies of one `nn.Sequential` of Linear and parameter-free (elementwise) modules.

    All K parameter sets live in one flat fp32 buffer, laid out tensor by tensor: the
    weights of layer 1 for every policy, then layer 2, ..., then the biases, each view
    (K, in, out) or (K, 1, out) contiguous. One buffer means one cast to the compute
    precision and one optimiser kernel per step.
    """

    def __init__(self, nets: Sequence[nn.Sequential]) -> None:
        self.k = len(nets)
        self.layers: list[int | nn.Module] = []  # an int is the index of a stacked Linear
        self.shapes: list[tuple[int, ...]] = []
        reference = nets[0]
        for position, module in enumerate(reference):
            if isinstance(module, nn.Linear):
                if module.bias is None:
                    raise ValueError("batched training needs every Linear of the policy to have a bias")
                self.layers.append(len(self.shapes) // 2)
                fan_in, fan_out = module.in_features, module.out_features
                self.shapes += [(self.k, fan_in, fan_out), (self.k, 1, fan_out)]
            elif any(True for _ in module.parameters()):
                raise ValueError(
                    f"batched training stacks Linear layers only; layer {position} ({type(module).__name__}) "
                    "has parameters: add its stacked form to study/learn/batched.py"
                )
            else:
                self.layers.append(module)
        for net in nets[1:]:
            if [_signature(m) for m in net] != [_signature(m) for m in reference]:
                raise ValueError("the policies of one stack must share one architecture (one PolicyConfig)")
        self.sizes = [int(np.prod(s)) for s in self.shapes]
        total = sum(self.sizes)
        self.flat = torch.zeros(-(-total // ALIGN) * ALIGN)
        self.sizes.append(len(self.flat) - total)  # the padding, split off last (a slice would cost a copy)
        views = self.views(self.flat)
        for k, net in enumerate(nets):
            for i, linear in enumerate(m for m in net if isinstance(m, nn.Linear)):
                views[2 * i][k].copy_(linear.weight.detach().T)
                views[2 * i + 1][k, 0].copy_(linear.bias.detach())

    def views(self, flat: torch.Tensor) -> list[torch.Tensor]:
        """(weight, bias) views of every stacked Linear, in layer order, into `flat` or a cast of it."""
        parts = torch.split(flat, self.sizes)
        return [part.view(shape) for part, shape in zip(parts, self.shapes, strict=False)]  # not the pad

    def forward(self, params: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """(K, B, in) -> (K, B, out): each policy's slice through its own weights."""
        views = self.views(params)
        for layer in self.layers:
            if isinstance(layer, int):
                x = torch.baddbmm(views[2 * layer + 1], x, views[2 * layer])
            else:
                x = layer(x)
        return x

    def write_back(self, nets: Sequence[nn.Sequential]) -> None:
        views = self.views(self.flat.detach())
        with torch.no_grad():
            for k, net in enumerate(nets):
                for i, linear in enumerate(m for m in net if isinstance(m, nn.Linear)):
                    linear.weight.copy_(views[2 * i][k].T)
                    linear.bias.copy_(views[2 * i + 1][k, 0])


def _signature(module: nn.Module) -> tuple:
    if isinstance(module, nn.Linear):
        return ("Linear", module.in_features, module.out_features)
    return (type(module).__name__,)


def epoch_batches(n: int, batch_size: int, generator: torch.Generator) -> Iterator[torch.Tensor]:
    """Index batches that visit every sample once per epoch, reshuffled each epoch."""
    batch_size = min(batch_size, n)
    while True:
        order = torch.randperm(n, generator=generator)
        yield from order[: n - n % batch_size].view(-1, batch_size)


def _index_blocks(
    streams: Sequence[Iterator[torch.Tensor]], offsets: Sequence[int], steps: int
) -> Iterator[tuple[int, torch.Tensor]]:
    """(first step, (block, K * batch) rows into the stacked data): CHECK_EVERY steps of all K at once."""
    for start in range(0, steps, CHECK_EVERY):
        count = min(CHECK_EVERY, steps - start)
        per_policy = [
            torch.stack(list(itertools.islice(stream, count))) + offset
            for stream, offset in zip(streams, offsets, strict=True)
        ]
        yield start, torch.cat(per_policy, dim=1)


def train_policies(
    demo_sets: Sequence[list[Demo]],
    config: PolicyConfig,
    seeds: Sequence[int],
    on_progress: Callable[[int], None] | None = None,
) -> list[Outcome]:
    """Train one policy per (demos, seed) with `config`; each outcome is what that policy gives alone.

    `on_progress(n)` reports n more policy-steps done (K policies x CHECK_EVERY steps at a time).
    """
    if len(demo_sets) != len(seeds) or not seeds:
        raise ValueError(f"need one seed per demo set, got {len(demo_sets)} sets and {len(seeds)} seeds")
    policies, data = [], []
    for demos, seed in zip(demo_sets, seeds, strict=True):
        torch.manual_seed(seed)  # the initial weights: drawn as a lone policy draws them
        obs, actions = training_arrays(demos)
        policy = MLPPolicy(obs, actions, config)
        with torch.no_grad():
            x = policy.obs_norm(torch.as_tensor(obs, dtype=torch.float32))
            y = policy.act_norm(torch.as_tensor(actions, dtype=torch.float32))
        policies.append(policy)
        data.append((x, y, torch.Generator().manual_seed(seed)))
    outcomes: list[Outcome | None] = [None] * len(policies)
    # A stack needs one batch size; a policy with fewer samples than config.batch_size has its own.
    by_batch: dict[int, list[int]] = {}
    for i, (x, _, _) in enumerate(data):
        by_batch.setdefault(min(config.batch_size, len(x)), []).append(i)
    for members in by_batch.values():
        stack = _train_stack([policies[i] for i in members], [data[i] for i in members], config, on_progress)
        for i, result in zip(members, stack, strict=True):
            outcomes[i] = result
    return outcomes  # type: ignore[return-value]  # every slot is filled above


def _train_stack(
    policies: list[MLPPolicy],
    data: list[tuple[torch.Tensor, torch.Tensor, torch.Generator]],
    config: PolicyConfig,
    on_progress: Callable[[int], None] | None,
) -> list[Outcome]:
    """K policies with one batch size through one stacked model; see the module docstring."""
    k, steps = len(policies), config.steps
    batch = min(config.batch_size, len(data[0][0]))
    dtype = compute_dtype(config.precision)
    net = StackedNet([p.net for p in policies])
    flat = net.flat.requires_grad_()
    x_all = torch.cat([x for x, _, _ in data]).to(dtype)  # inputs cast once, not at every step
    y_all = torch.cat([y for _, y, _ in data])
    offsets = np.cumsum([0] + [len(x) for x, _, _ in data[:-1]]).tolist()
    streams = [epoch_batches(len(x), batch, g) for x, _, g in data]
    # fused: one kernel for the whole update of all K policies instead of one per tensor
    optimiser = torch.optim.AdamW([flat], lr=config.lr, weight_decay=config.weight_decay, fused=True)
    group = optimiser.param_groups[0]
    factor = _warmup_cosine(config)
    lrs = [config.lr * factor(step) for step in range(steps)]  # what LambdaLR would set, without its calls
    losses = torch.empty(steps, k)
    diverged: dict[int, tuple[int, float]] = {}
    start = time.perf_counter()
    for block_start, rows in _index_blocks(streams, offsets, steps):
        block = []
        for step, idx in enumerate(rows, start=block_start):
            xb = x_all.index_select(0, idx).view(k, batch, -1)
            yb = y_all.index_select(0, idx).view(k, batch, -1)
            params = flat if dtype == torch.float32 else flat.to(dtype)
            per_policy = (net.forward(params, xb).float() - yb).square().mean(dim=(1, 2))  # MSE each
            optimiser.zero_grad(set_to_none=True)
            per_policy.sum().backward()  # d(sum)/d(loss_k) = 1: each slice gets its own loss's gradient
            group["lr"] = lrs[step]
            optimiser.step()
            block.append(per_policy.detach())
        losses[block_start : block_start + len(block)] = torch.stack(block)  # one copy, no per-step sync
        _note_divergence(losses[block_start : block_start + len(block)], block_start, diverged)
        if on_progress is not None:
            on_progress(len(block) * k)
        if len(diverged) == k:
            break
    seconds = time.perf_counter() - start
    net.write_back([p.net for p in policies])
    outcomes: list[Outcome] = []
    for i, policy in enumerate(policies):
        if i in diverged:
            step, value = diverged[i]
            outcomes.append(
                FloatingPointError(
                    f"training loss became {value} at step {step}; lower policy.lr (now {config.lr})"
                )
            )
        else:
            series = losses[:, i].numpy().astype(np.float64)
            outcomes.append(TrainResult(policy.eval(), series, seconds / k, steps * batch, k))
    return outcomes


def _note_divergence(block: torch.Tensor, start: int, diverged: dict[int, tuple[int, float]]) -> None:
    """Record (first step, value) of each policy whose loss stopped being finite in `block`."""
    bad = ~torch.isfinite(block)
    for i in torch.nonzero(bad.any(0)).flatten().tolist():
        if i not in diverged:
            row = int(torch.nonzero(bad[:, i])[0])
            diverged[i] = (start + row, float(block[row, i]))
