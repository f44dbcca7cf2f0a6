"""Demo-SCORE: judge demos by where the pool's own policy succeeds and fails when rolled out.

Chen, Kim, Xie, Wahid, Finn, Sadigh (2025), "Curating Demonstrations using
Online Experience" (Demo-SCORE). Train a policy on the whole pool, roll it out
in the simulator, and fit a small classifier to tell the states of successful
rollouts from those of failed ones. A demo whose states look like failures is
one the policy picked up its failures from:

    score_i = (1 / T_i) sum_t sigmoid(f(s_t, t))      f: the success classifier

Our version, one round of it:
* The policy is nonparametric BC (VINN: Pari, Shafiullah, Arunachalam, Pinto
  2022, "The Surprising Effectiveness of Representation Learning for Visual
  Imitation"): at every step it looks up the `n_neighbours` pool steps nearest
  to its [state, t / horizon] (z-scored) and plays the action of one of them,
  drawn at random. Demo-SCORE's policies are stochastic and multimodal
  (diffusion); so is this one, where a regression is not. Measured when the
  metric was built: a deterministic MLP regression of the structural pool averages
  "hold" and "let go" into a grip too weak to hold, and fails every rollout,
  which leaves the classifier nothing to contrast; Gaussian and mixture-density
  MLPs, sampled, fail almost every rollout in both regimes.
* It acts on the simulator's recorded state (what a `DemoView` holds), not on
  the job policy's noisy observation, so it is rolled out on the inputs it was
  trained on, and the classifier sees rollout states and demo states alike.
* The classifier is a small MLP with weight decay, trained for a few epochs
  with the two outcomes weighted equally (a rare outcome is not drowned);
  Demo-SCORE guards against over-fitting the rollouts the same way, by small
  models and early stopping.
* If every rollout succeeds (or every one fails), nothing separates the
  demos: the metric raises, naming the options to change, so the job is
  recorded as failed instead of curating by demo id (every score alike).

The simulator comes from the job through `EnvHandle` (`needs_env`): physics
and a seed for the rollouts' initial states and action noise, from streams of
their own; the handle carries nothing about the pool or its labels.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch
from sklearn.neighbors import KDTree
from torch.nn import functional

from study.data.demos import DemoView
from study.metrics import learned
from study.metrics.base import EnvHandle, MetricError, require_int
from study.metrics.registry import register_metric

INITIAL_STATES, NEIGHBOUR_CHOICE = 1, 2  # the handle's streams used by the rollouts
# A small classifier, few epochs, some weight decay: it must not memorise a hundred rollouts.
CLASSIFIER = learned.Training(hidden=64, epochs=5.0, weight_decay=0.01)


def weighted_bce(pred: torch.Tensor, target: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    loss = functional.binary_cross_entropy_with_logits(pred[..., 0], target, reduction="none")
    return (weight * loss).mean(dim=1)


@dataclass
class Rollouts:
    states: np.ndarray  # (n, T, d_s) recorded states
    success: np.ndarray  # (n,) bool


def roll_out(handle: EnvHandle, steps: learned.Steps, n: int, n_neighbours: int) -> Rollouts:
    """n episodes of the sampled nearest-neighbour policy on the pool's steps, stepped as one batch."""
    env, horizon = handle.make(), handle.testbed.horizon
    tree = KDTree(steps.x)
    state = env.reset(handle.testbed.sample_starts(handle.rng(INITIAL_STATES), n))
    choice = handle.rng(NEIGHBOUR_CHOICE)
    states = np.empty((n, horizon, steps.x.shape[1] - 1))
    k = min(n_neighbours, len(steps.x))
    for t in range(horizon):
        states[:, t] = state.physical()
        _, near = tree.query(steps.inputs(states[:, t], np.full(n, t), horizon), k=k)
        picked = near[np.arange(n), choice.integers(0, k, size=n)]
        state = env.step(state, env.clip_action(steps.actions(steps.y[picked])))
    return Rollouts(states, env.success(state))


@register_metric(order=11)
@dataclass
class DemoScore:
    """Mean over a demo's states of a classifier of rollout success, from the pool's own policy."""

    name: str = "demo_score"
    label: ClassVar[str] = "Demo-SCORE"
    family: ClassVar[str] = "policy-aware"
    needs_env: ClassVar[bool] = True
    n_rollouts: int = 100
    n_neighbours: int = 5
    training: learned.Training = CLASSIFIER  # or a mapping of its fields
    seed: int = 0
    env: EnvHandle | None = None

    def __post_init__(self) -> None:
        self.n_rollouts = require_int("n_rollouts", self.n_rollouts, 1)
        self.n_neighbours = require_int("n_neighbours", self.n_neighbours, 1)
        self.seed = require_int("seed", self.seed, 0)
        self.training = learned.Training.of(self.training, CLASSIFIER)

    def with_env(self, env: EnvHandle) -> DemoScore:
        return dataclasses.replace(self, env=env)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        if self.env is None:
            raise MetricError(
                f"metric {self.name!r} rolls a policy out in the simulator and was given none: "
                "the job passes it through study.metrics.with_env(metric, EnvHandle.for_job(testbed, seed))"
            )
        width = self.env.testbed.layout.state_dim
        if views[0].states.shape[1] != width:
            raise MetricError(
                f"metric {self.name!r}: the pool's states have {views[0].states.shape[1]} columns, the "
                f"simulator's {width}; Demo-SCORE needs demos recorded in the simulator it rolls out in"
            )
        order, _ = learned.content_order(views)
        steps = learned.step_rows(views, order, self.env.testbed.horizon)
        rollouts = roll_out(self.env, steps, self.n_rollouts, self.n_neighbours)
        rate = float(rollouts.success.mean())
        if rate in (0.0, 1.0):
            raise MetricError(self._degenerate(bool(rate)))
        with learned.seeded(self.seed):
            classifier = self._classifier(steps, rollouts)
        logit = learned.predict(classifier, steps.x, self.name)[0, :, 0]
        return learned.per_view_mean(1.0 / (1.0 + np.exp(-logit)), steps.owner, len(views))

    def _degenerate(self, succeeded: bool) -> str:
        """Why every rollout having one outcome leaves no score, and what to change."""
        fix = "raise metric.n_rollouts" + ("" if succeeded else " or lower metric.n_neighbours")
        outcome = "succeeded" if succeeded else "failed"
        return (
            f"metric {self.name!r}: all {self.n_rollouts} rollouts of the pool's policy {outcome}, so "
            f"the success classifier has nothing to contrast and every demo would score alike; {fix}"
        )

    def _classifier(self, steps: learned.Steps, rollouts: Rollouts) -> learned.MLPEnsemble:
        n, horizon, _ = rollouts.states.shape
        t = np.tile(np.arange(horizon), n)
        x = steps.inputs(rollouts.states.reshape(n * horizon, -1), t, horizon)
        label = np.repeat(rollouts.success.astype(np.float32), horizon)
        rate = label.mean()
        weight = np.where(label > 0, 0.5 / rate, 0.5 / (1 - rate)).astype(np.float32)  # outcomes alike
        model = learned.MLPEnsemble(1, x.shape[1], 1, self.training.hidden)
        rows = [np.arange(len(x))]
        return learned.fit(model, x, label, rows, self.training, self.name, weighted_bce, weight)
