"""What the policy-aware metrics share: content order, per-step arrays, small MLP ensembles.

Order invariance. A metric's scores must not depend on the order of its views,
but minibatch SGD does. Every learned metric therefore works in *content
order*: views sorted by a digest of their bytes, so a shuffled pool is the
same training set in the same order, and identical demos fall into one group
(one fold, one bootstrap draw) and get identical scores.

Per-step inputs are what the job's policy sees of a state: the state columns
plus the step index over the horizon (t / T, T = the longest demo unless the
simulator says otherwise), both z-scored over the pool. Targets are actions,
z-scored the same way, so every action channel weighs alike whatever its unit.

`MLPEnsemble` holds M independent two-hidden-layer MLPs as stacked weights and
runs them with batched matmuls: k cross-fitting folds or an ensemble of M cost
one training loop on one core, not M. Training is by AdamW on random minibatches
drawn from each member's own rows; its length is `epochs` passes over the
member's rows, capped at `max_steps` so a huge pool cannot blow the budget.
`Training` holds these settings once for every learned metric: its config is the
nested `metric.training` (conf/metric/training/default.yaml, which each learned
metric's YAML composes into its defaults list).
All torch randomness runs inside `seeded`, so the metric's `seed` fixes it
without touching the process's global generator.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from study.checks import ConfigError
from study.data.demos import DemoView
from study.metrics.base import MetricError, require, require_int

STD_FLOOR = 1e-3  # constant columns (rotations of a scripted expert) are left unscaled, not divided by 0
PREDICT_CHUNK = 16_384  # rows per forward pass at inference: bounded memory at any pool size


def content_order(views: Sequence[DemoView]) -> tuple[np.ndarray, np.ndarray]:
    """(order, group): views sorted by content digest, and each view's rank among distinct contents."""
    digests = []
    for v in views:
        h = hashlib.blake2b(digest_size=16)
        for a in (v.states, v.actions):
            h.update(np.asarray(a.shape, dtype=np.int64).tobytes())
            h.update(np.ascontiguousarray(a).tobytes())
        digests.append(h.hexdigest())
    keys = np.array(digests)
    order = np.argsort(keys, kind="stable")
    _, group = np.unique(keys, return_inverse=True)
    return order, group


@dataclass(frozen=True)
class Steps:
    """Per-step rows of a pool in content order: inputs x, actions y, owning view, z-score stats."""

    x: np.ndarray  # (N, d_s + 1) z-scored [state, t / horizon]
    y: np.ndarray  # (N, d_a) z-scored actions
    owner: np.ndarray  # (N,) index of the view (in the caller's order) each row belongs to
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: np.ndarray
    y_std: np.ndarray

    def inputs(self, states: np.ndarray, t: np.ndarray, horizon: int) -> np.ndarray:
        """New [state, t / horizon] rows (a rollout's) in this pool's z-scored units."""
        raw = np.column_stack([states, t / horizon])
        return ((raw - self.x_mean) / self.x_std).astype(np.float32)

    def actions(self, z: np.ndarray) -> np.ndarray:
        """Actions in the simulator's units from z-scored ones."""
        return z * self.y_std + self.y_mean


def _zscore(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    mean, std = a.mean(axis=0), np.maximum(a.std(axis=0), STD_FLOOR)
    return ((a - mean) / std).astype(np.float32), mean, std


def step_rows(views: Sequence[DemoView], order: np.ndarray, horizon: int | None = None) -> Steps:
    """Every step of every view, views in `order`; time is t / horizon (default: the longest view)."""
    widths = {(v.states.shape[1], v.actions.shape[1]) for v in views}
    if len(widths) > 1:
        raise ValueError(f"all demos must have the same state and action widths, got {sorted(widths)}")
    horizon = horizon or max(v.length for v in views)
    chosen = [views[i] for i in order]
    t = np.concatenate([np.arange(v.length) for v in chosen]) / horizon
    raw_x = np.column_stack([np.concatenate([v.states for v in chosen]), t])
    x, x_mean, x_std = _zscore(raw_x)
    y, y_mean, y_std = _zscore(np.concatenate([v.actions for v in chosen]))
    owner = np.repeat(order, [v.length for v in chosen])
    return Steps(x, y, owner, x_mean, x_std, y_mean, y_std)


def per_view_mean(values: np.ndarray, owner: np.ndarray, n: int) -> np.ndarray:
    """(n,) mean of per-row `values` over the rows each view owns."""
    return np.bincount(owner, weights=values, minlength=n) / np.bincount(owner, minlength=n)


@contextmanager
def seeded(seed: int) -> Iterator[None]:
    """Torch's CPU generator seeded with `seed` inside, restored after (no global side effect)."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        yield


@dataclass(frozen=True)
class Training:
    """How the small models of a learned metric are fitted: its config section `metric.training`."""

    hidden: int = 128
    epochs: float = 20.0
    max_steps: int = 3000
    batch_size: int = 512
    lr: float = 1e-3
    weight_decay: float = 0.0

    def __post_init__(self) -> None:
        require_int("training.hidden", self.hidden, 1)
        require(math.isfinite(self.epochs) and self.epochs > 0, "training.epochs", self.epochs, "> 0")
        require_int("training.max_steps", self.max_steps, 1)
        require_int("training.batch_size", self.batch_size, 1)
        require(math.isfinite(self.lr) and self.lr > 0, "training.lr", self.lr, "> 0")
        require(self.weight_decay >= 0, "training.weight_decay", self.weight_decay, ">= 0")

    def steps(self, rows: int) -> int:
        """Optimiser steps for `rows` training rows: `epochs` passes, at least 1, at most max_steps."""
        return max(1, min(self.max_steps, math.ceil(self.epochs * rows / self.batch_size)))

    @classmethod
    def of(cls, value: Training | Mapping[str, Any], default: Training) -> Training:
        """`value` as a `Training`: a mapping (the YAML's `metric.training`, or some of its keys from
        Python) sets those fields of the metric's `default`."""
        if isinstance(value, Training):
            return value
        fields = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(value) - set(fields))
        if unknown:
            raise ConfigError(
                f"metric.training.{unknown[0]} is not a training option; the options are {', '.join(fields)}"
            )
        return dataclasses.replace(default, **value)


class MLPEnsemble(nn.Module):
    """M independent MLPs d_in -> hidden -> hidden -> d_out, run together: (M, B, d_in) -> (M, B, d_out)."""

    def __init__(self, members: int, d_in: int, d_out: int, hidden: int) -> None:
        super().__init__()
        sizes = [(d_in, hidden), (hidden, hidden), (hidden, d_out)]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in sizes:
            bound = 1.0 / math.sqrt(fan_in)  # nn.Linear's default initialisation, per member
            self.weights.append(nn.Parameter(torch.empty(members, fan_in, fan_out).uniform_(-bound, bound)))
            self.biases.append(nn.Parameter(torch.empty(members, 1, fan_out).uniform_(-bound, bound)))

    @property
    def members(self) -> int:
        return self.weights[0].shape[0]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.baddbmm(b, x, w)
            if i < last:
                x = torch.relu(x)
        return x


# A loss maps (prediction (M, B, d_out), target (M, B, ...), row weights (M, B)) to one scalar
# per member (M,); the members' losses are summed, so each member follows its own gradient.
Loss = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]


def mse(pred: torch.Tensor, target: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    return (weight[..., None] * (pred - target) ** 2).mean(dim=(1, 2))


def fit(
    model: MLPEnsemble,
    x: np.ndarray,
    target: np.ndarray,
    rows: Sequence[np.ndarray],
    training: Training,
    metric: str,
    loss: Loss = mse,
    weight: np.ndarray | None = None,
) -> MLPEnsemble:
    """Train member m on rows[m] of (x, target); call inside `seeded`. Raises if the loss diverges."""
    xs, ts = torch.as_tensor(x), torch.as_tensor(target)
    ws = torch.ones(len(x)) if weight is None else torch.as_tensor(weight, dtype=torch.float32)
    lengths = torch.tensor([len(r) for r in rows])
    table = torch.zeros(len(rows), int(lengths.max()), dtype=torch.long)  # member m's rows, padded
    for m, r in enumerate(rows):
        table[m, : len(r)] = torch.as_tensor(r)
    optimiser = torch.optim.AdamW(model.parameters(), lr=training.lr, weight_decay=training.weight_decay)
    batch = min(training.batch_size, int(lengths.min()))
    member = torch.arange(len(rows))[:, None]
    for step in range(training.steps(int(lengths.min()))):
        # With replacement: each member draws `batch` of its own rows, uniformly.
        pick = (torch.rand(len(rows), batch) * lengths[:, None]).long()
        idx = table[member, pick]
        value = loss(model(xs[idx]), ts[idx], ws[idx]).sum()
        if not torch.isfinite(value):
            raise MetricError(
                f"metric {metric!r}: training loss became {value.item()} at step {step}; "
                f"its models diverge: lower metric.training.lr (now {training.lr:g})"
            )
        optimiser.zero_grad(set_to_none=True)
        value.backward()
        optimiser.step()
    return model.eval()


@torch.no_grad()
def predict(model: MLPEnsemble, x: np.ndarray, metric: str) -> np.ndarray:
    """(M, N, d_out) every member's output on every row of x, in chunks; finite or an error."""
    parts = []
    for i in range(0, len(x), PREDICT_CHUNK):
        chunk = torch.as_tensor(x[i : i + PREDICT_CHUNK])
        parts.append(model(chunk.expand(model.members, -1, -1)).numpy())
    out = np.concatenate(parts, axis=1).astype(np.float64)
    if not np.isfinite(out).all():
        raise MetricError(
            f"metric {metric!r}: its models predict non-finite values; they diverged: "
            "lower metric.training.lr"
        )
    return out


def fit_predict(
    steps: Steps, rows: Sequence[np.ndarray], training: Training, seed: int, metric: str
) -> np.ndarray:
    """(M, N, d_a): an ensemble of BC models, member m trained (seeded) on rows[m] of the pool's steps,
    predicting the action of every step."""
    with seeded(seed):
        model = MLPEnsemble(len(rows), steps.x.shape[1], steps.y.shape[1], training.hidden)
        fit(model, steps.x, steps.y, rows, training, metric)
    return predict(model, steps.x, metric)
