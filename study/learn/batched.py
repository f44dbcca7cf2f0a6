"""Several behaviour-cloning policies trained as one stacked model: K MLPs, one batched matmul per layer.

Each training step of one small MLP costs more in per-operation overhead than in
arithmetic, so K policies that share a learner (the same `PolicyConfig`) but not
their demos or seeds are stepped together: every Linear layer of the K networks
becomes one (K, in, out) weight applied with `baddbmm`, the K masked losses are
summed into one backward pass, and one fused AdamW step updates all K parameter
sets (and, with `policy.ema_decay`, one lerp updates all K weight averages).

The numbers of a policy do not depend on which others share its stack: each
policy's held-out split, initial weights and batch order come from its own seed
exactly as they would alone, every operation acts on each policy's slice
separately, the held-out loss of a policy is computed on its slice alone, and the
batched matmul computes a slice with the same kernel whatever K is (pinned by
`tests/test_batched.py`). `train_policy` is this path with K = 1, so a job gives
the same numbers alone, in a group, or under any launcher.

A flow-matching policy (`policy.objective=flow`, `study.learn.flow`) trains through the
same stack: its denoiser is the same Linear-ReLU stack, and each step replaces a
policy's (frames, chunk) batch by its (noisy input, target) pairs, drawn from that
policy's own noise stream on its own slice (`flow.TrainingPairs`).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from study.data.demos import Demo
from study.learn.factory import Policy, build_policy
from study.learn.policy import PolicyConfig
from study.learn.precision import compute_dtype
from study.learn.train import TrainResult, ema_decay_at, epoch_batches, split_holdout, warmup_cosine
from study.learn.windows import Windows, make_windows, step_arrays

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
        return self.apply(self.views(params), x)

    def apply(self, views: Sequence[torch.Tensor], x: torch.Tensor) -> torch.Tensor:
        """The layers with the given (weight, bias) views: all K, or one policy's [k : k + 1].

        A ReLU right after a stacked Linear runs in place on that Linear's fresh output (its
        backward does not keep it): the same values without a new (K, B, width) tensor per layer,
        about 5% of an fp32 step on AVX2. Never in place on the caller's input."""
        fresh = False  # x was made by the stacked Linear just before
        for layer in self.layers:
            if isinstance(layer, int):
                x, fresh = torch.baddbmm(views[2 * layer + 1], x, views[2 * layer]), True
            else:
                x = x.relu_() if fresh and isinstance(layer, nn.ReLU) else layer(x)
                fresh = False
        return x

    def slices(self, flat: torch.Tensor, k: int) -> list[torch.Tensor]:
        """A copy of policy k's (1, in, out) / (1, 1, out) tensors in `flat`."""
        return [view[k : k + 1].clone() for view in self.views(flat.detach())]

    def load(self, net: nn.Sequential, slices: Sequence[torch.Tensor]) -> None:
        """Copy one policy's tensors (`slices`, or a [k : k + 1] of the views) into its module."""
        with torch.no_grad():
            for i, linear in enumerate(m for m in net if isinstance(m, nn.Linear)):
                linear.weight.copy_(slices[2 * i][0].T)
                linear.bias.copy_(slices[2 * i + 1][0, 0])

    def write_back(self, nets: Sequence[nn.Sequential], flat: torch.Tensor | None = None) -> None:
        views = self.views((self.flat if flat is None else flat).detach())
        for k, net in enumerate(nets):
            self.load(net, [view[k : k + 1] for view in views])


def _signature(module: nn.Module) -> tuple:
    if isinstance(module, nn.Linear):
        return ("Linear", module.in_features, module.out_features)
    return (type(module).__name__,)


@dataclass
class _Samples:
    """One policy's training (or held-out) rows, normalised with its own normalisers."""

    x: torch.Tensor  # (n, history * d_o) flattened frames
    y: torch.Tensor  # (n, chunk, d_a) action chunks
    mask: torch.Tensor  # (n, chunk) float, 1 where the target is a real action

    @classmethod
    def of(cls, policy: Policy, windows: Windows) -> _Samples:
        with torch.no_grad():
            x = policy.obs_norm(torch.as_tensor(windows.frames, dtype=torch.float32)).flatten(1)
            y = policy.act_norm(torch.as_tensor(windows.targets, dtype=torch.float32))
        return cls(x, y, torch.as_tensor(windows.mask, dtype=torch.float32))


@dataclass
class _Member:
    """A policy of a stack: its module, its data and its batch stream."""

    policy: Policy
    train: _Samples
    val: _Samples | None
    generator: torch.Generator
    seed: int

    @classmethod
    def of(cls, demos: list[Demo], config: PolicyConfig, seed: int) -> _Member:
        torch.manual_seed(seed)  # the initial weights: drawn as a lone policy draws them
        generator = torch.Generator().manual_seed(seed)
        train_demos, val_demos = split_holdout(demos, config.holdout, seed)
        policy = build_policy(*step_arrays(train_demos), config)
        windows = make_windows(train_demos, config.history, config.chunk)
        val = (
            _Samples.of(policy, make_windows(val_demos, config.history, config.chunk)) if val_demos else None
        )
        if val is not None:  # what the class trains on, on the held-out split: drawn once
            val = _Samples(*type(policy).held_out_pairs(val.x, val.y, seed, config), val.mask)
        return cls(policy, _Samples.of(policy, windows), val, generator, seed)


def masked_mse(prediction: torch.Tensor, y: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """(K, B, chunk, d_a) predictions and targets, (K, B, chunk) mask -> (K,) MSE over real targets."""
    error = (prediction - y).square().mean(-1)
    return (error * mask).sum((1, 2)) / mask.sum((1, 2))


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
    members = [_Member.of(demos, config, seed) for demos, seed in zip(demo_sets, seeds, strict=True)]
    outcomes: list[Outcome | None] = [None] * len(members)
    # A stack needs one batch size; a policy with fewer samples than config.batch_size has its own.
    by_batch: dict[int, list[int]] = {}
    for i, member in enumerate(members):
        by_batch.setdefault(min(config.batch_size, len(member.train.x)), []).append(i)
    for batch, indices in by_batch.items():
        stack = _Stack([members[i] for i in indices], config, batch)
        for i, result in zip(indices, stack.train(on_progress), strict=True):
            outcomes[i] = result
    return outcomes  # type: ignore[return-value]  # every slot is filled above


class _Checkpoint:
    """One policy's lowest held-out loss so far, and a copy of its weights then."""

    def __init__(self) -> None:
        self.loss, self.step, self.slices, self.history = math.inf, 0, None, []

    def offer(self, loss: float, step: int, slices: Callable[[], list[torch.Tensor]]) -> None:
        self.history.append(loss)
        if loss < self.loss:
            self.loss, self.step, self.slices = loss, step, slices()


class _Stack:
    """K policies with one batch size through one stacked model; see the module docstring."""

    def __init__(self, members: list[_Member], config: PolicyConfig, batch: int) -> None:
        self.members, self.config, self.batch, self.k = members, config, batch, len(members)
        self.dtype = compute_dtype(config.precision)
        self.net = StackedNet([m.policy.net for m in members])
        self.action_dim = members[0].policy.action_dim
        self.seeds = [m.seed for m in members]
        self.checkpoints = [_Checkpoint() if m.val is not None else None for m in members]

    def predict(self, views: Sequence[torch.Tensor], x: torch.Tensor) -> torch.Tensor:
        """(K, B, in) -> (K, B, chunk, d_a) normalised prediction in fp32, as `MLPPolicy.forward` (or a
        flow policy's network output, before `FlowPolicy.velocity` turns it into a velocity)."""
        out = self.net.apply(views, x).float()
        out = out.view(out.shape[0], out.shape[1], self.config.chunk, self.action_dim)
        return torch.tanh(out) if self.config.tanh else out

    def train(self, on_progress: Callable[[int], None] | None) -> list[Outcome]:
        config, k, batch, steps = self.config, self.k, self.batch, self.config.steps
        flat = self.net.flat.requires_grad_()
        ema = flat.detach().clone() if config.ema_decay > 0 else None  # the K weight averages, one buffer
        data = [m.train for m in self.members]
        x_all = torch.cat([d.x for d in data]).to(self.dtype)  # inputs cast once, not at every step
        y_all, mask_all = torch.cat([d.y for d in data]), torch.cat([d.mask for d in data])
        offsets = np.cumsum([0] + [len(d.x) for d in data[:-1]]).tolist()
        streams = [epoch_batches(len(m.train.x), batch, m.generator) for m in self.members]
        # what the class trains on (a flow's noisy inputs and targets, from each policy's own stream)
        pairs = type(self.members[0].policy).training_pairs(self.seeds, config)
        # fused: one kernel for the whole update of all K policies instead of one per tensor
        optimiser = torch.optim.AdamW([flat], lr=config.lr, weight_decay=config.weight_decay, fused=True)
        group = optimiser.param_groups[0]
        factor = warmup_cosine(config)
        lrs = [
            config.lr * factor(step) for step in range(steps)
        ]  # what LambdaLR would set, without its calls
        losses = torch.empty(steps, k)
        diverged: dict[int, tuple[int, float]] = {}
        start = time.perf_counter()
        for block_start, rows in _index_blocks(streams, offsets, steps):
            block = []
            for step, idx in enumerate(rows, start=block_start):
                params = flat if self.dtype == torch.float32 else flat.to(self.dtype)
                xb = x_all.index_select(0, idx).view(k, batch, -1)
                yb = y_all.index_select(0, idx).view(k, batch, config.chunk, self.action_dim)
                if pairs is not None:
                    xb, yb = pairs(xb, yb)
                prediction = self.predict(self.net.views(params), xb)
                per_policy = masked_mse(prediction, yb, mask_all.index_select(0, idx).view(k, batch, -1))
                optimiser.zero_grad(set_to_none=True)
                per_policy.sum().backward()  # d(sum)/d(loss_k) = 1: each slice gets its own loss's gradient
                group["lr"] = lrs[step]
                optimiser.step()
                if ema is not None:
                    ema.lerp_(flat.detach(), 1 - ema_decay_at(config, step))
                block.append(per_policy.detach())
                if step + 1 == steps or (step + 1) % config.eval_every == 0:
                    self._offer(flat.detach() if ema is None else ema, step + 1)
            losses[block_start : block_start + len(block)] = torch.stack(block)  # one copy, no per-step sync
            _note_divergence(losses[block_start : block_start + len(block)], block_start, diverged)
            if on_progress is not None:
                on_progress(len(block) * k)
            if len(diverged) == k:
                break
        seconds = time.perf_counter() - start
        return self._outcomes(flat.detach() if ema is None else ema, losses, seconds, diverged)

    @torch.no_grad()
    def _offer(self, source: torch.Tensor, step: int) -> None:
        """Each held-out policy's loss on its own slice of `source` (fp32), keeping its best weights."""
        views = self.net.views(source)
        for i, (member, checkpoint) in enumerate(zip(self.members, self.checkpoints, strict=True)):
            if checkpoint is None or member.val is None:
                continue
            mine = [view[i : i + 1] for view in views]
            val = member.val
            loss = masked_mse(self.predict(mine, val.x[None]), val.y[None], val.mask[None])
            checkpoint.offer(float(loss[0]), step, lambda i=i: self.net.slices(source, i))

    def _outcomes(
        self,
        source: torch.Tensor,
        losses: torch.Tensor,
        seconds: float,
        diverged: dict[int, tuple[int, float]],
    ) -> list[Outcome]:
        config, k = self.config, self.k
        self.net.write_back([m.policy.net for m in self.members], source)
        outcomes: list[Outcome] = []
        for i, (member, checkpoint) in enumerate(zip(self.members, self.checkpoints, strict=True)):
            if i in diverged:
                step, value = diverged[i]
                outcomes.append(
                    FloatingPointError(
                        f"training loss became {value} at step {step}; lower policy.lr (now {config.lr})"
                    )
                )
                continue
            selected, history = config.steps, np.zeros(0)
            if checkpoint is not None and checkpoint.slices is not None:
                self.net.load(member.policy.net, checkpoint.slices)
                selected, history = checkpoint.step, np.array(checkpoint.history)
            series = losses[:, i].numpy().astype(np.float64)
            samples = config.steps * self.batch
            outcomes.append(
                TrainResult(member.policy.eval(), series, seconds / k, samples, selected, history, k)
            )
        return outcomes


def _note_divergence(block: torch.Tensor, start: int, diverged: dict[int, tuple[int, float]]) -> None:
    """Record (first step, value) of each policy whose loss stopped being finite in `block`."""
    bad = ~torch.isfinite(block)
    for i in torch.nonzero(bad.any(0)).flatten().tolist():
        if i not in diverged:
            row = int(torch.nonzero(bad[:, i])[0])
            diverged[i] = (start + row, float(block[row, i]))


def train_policy(
    demos: list[Demo],
    config: PolicyConfig,
    seed: int,
    on_progress: Callable[[int], None] | None = None,
) -> TrainResult:
    """Fit the policy by masked MSE on normalised action chunks (with `objective=flow`, on the flow's
    targets at noisy chunks); `on_progress(n)`: n more steps done."""
    outcome = train_policies([demos], config, [seed], on_progress)[0]
    if isinstance(outcome, FloatingPointError):
        raise outcome
    return outcome
