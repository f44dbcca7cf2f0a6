"""Isolation forest on action summaries: how easily a demo is isolated from the pool.

Liu, Ting, Zhou (2008), "Isolation Forest", ICDM. Random axis-aligned splits
isolate an outlier in few steps; with h(x) the path length averaged over
trees and c(m) the average path length of an unsuccessful BST search over m
samples, the anomaly score is s(x) = 2^(-E[h(x)] / c(m)). scikit-learn's
`score_samples` returns -s(x), so higher = more normal = better demo, used as
is. The forest is fitted on the pool being scored (unsupervised: no clean
reference set exists at curation time). The paper says only "action-derived
summary features"; `features` picks them:
- `action_summary` (default): mean, std, min, max of the actions and of their
  step-to-step changes (`features.action_summary`);
- `abs_action_summary`: mean, std, max, min, rms of the action magnitudes |a|, as the
  seed paper's public code summarises them (`features.abs_action_summary`).
`standardise` z-scores each feature over the pool first (the public code does; axis-
aligned splits are scale-free, so it changes only how splits are drawn).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from sklearn.ensemble import IsolationForest
from sklearn.preprocessing import StandardScaler

from study.data.demos import DemoView
from study.metrics import features
from study.metrics.base import require, require_int
from study.metrics.reference import ReferenceFit
from study.metrics.registry import register_metric

FEATURES = {"action_summary": features.action_summary, "abs_action_summary": features.abs_action_summary}


@register_metric(order=4, paper=True)
@dataclass
class IForest(ReferenceFit):
    """`IsolationForest.score_samples` of each demo's action summary, fitted on the pool itself."""

    name: str = "iforest"
    label: ClassVar[str] = "isolation forest"
    family: ClassVar[str] = "action-only"
    n_estimators: int = 200
    seed: int = 0
    features: str = "action_summary"
    standardise: bool = False
    fit_on: str = "pool"  # pool: the forest grows on the pool; clean_set: on clean demos (reference.py)

    def __post_init__(self) -> None:
        require(self.features in FEATURES, "features", self.features, " | ".join(FEATURES))
        self.check_fit_on()
        self.n_estimators = require_int("n_estimators", self.n_estimators, 1)
        self.seed = require_int("seed", self.seed, 0)

    def score(self, views: Sequence[DemoView]) -> np.ndarray:
        x = FEATURES[self.features](views)
        fit = FEATURES[self.features](self.reference(views)) if self.needs_clean_set else x
        if self.standardise:
            scaler = StandardScaler().fit(fit)
            x, fit = scaler.transform(x), scaler.transform(fit)
        forest = IsolationForest(n_estimators=self.n_estimators, random_state=self.seed)
        # Fitted on content-sorted rows: its 256-row subsamples then do not depend on the pool's order.
        return forest.fit(fit[features.canonical_order(fit)]).score_samples(x)
