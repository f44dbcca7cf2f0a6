"""Stage 3, the curation metrics: one scorer per file, each registered on its class (`registry`).

The name lists are read from the registry, never typed: `DETECTORS` (every audited metric: the
paper's seven in its order, then the policy-aware ones and gripper timing), `PAPER_DETECTORS`
(the seven the paper's tables and claims are about), `CONDITIONS` and `PAPER_CONDITIONS` (those
plus `oracle` and `none`, which read labels or skip curation and are handled by the runner), each
metric's display label and family. Importing a metric's module registers it, so every metric is imported here.
"""

from __future__ import annotations

from study.metrics.alignment import Alignment
from study.metrics.base import EnvHandle, Metric, MetricError, checked_scores, with_env
from study.metrics.bc_loss import BCLoss
from study.metrics.deminf import DemInf
from study.metrics.demo_score import DemoScore
from study.metrics.detection import auroc, per_defect_auroc, roc_curve
from study.metrics.ensemble import Ensemble
from study.metrics.entropy import Entropy
from study.metrics.gripper_timing import GripperTiming
from study.metrics.iforest import IForest
from study.metrics.knn import KNN
from study.metrics.length import Length
from study.metrics.policy_disagreement import PolicyDisagreement
from study.metrics.registry import FAMILIES, register_metric, registered
from study.metrics.smoothness import Smoothness

METRICS: dict[str, type] = {entry.name: entry.cls for entry in registered()}
# The paper's seven, in its order: what its tables and claims are about.
PAPER_METRICS: dict[str, type] = {entry.name: entry.cls for entry in registered() if entry.paper}
# Not in the paper: scorers that fit a policy or an estimator to the pool.
POLICY_AWARE_METRICS: dict[str, type] = {
    name: cls for name, cls in METRICS.items() if cls.family == "policy-aware"
}
ORACLE, NO_CURATION = "oracle", "none"
DETECTORS: tuple[str, ...] = tuple(METRICS)
PAPER_DETECTORS: tuple[str, ...] = tuple(PAPER_METRICS)
CONDITIONS: tuple[str, ...] = (*DETECTORS, ORACLE, NO_CURATION)
PAPER_CONDITIONS: tuple[str, ...] = (*PAPER_DETECTORS, ORACLE, NO_CURATION)
# Metrics that score a recorded dataset alone: not those that roll policies out in the simulator.
OFFLINE_METRICS: tuple[str, ...] = tuple(
    m for m, cls in METRICS.items() if not getattr(cls, "needs_env", False)
)
# The sweeps' metric lists: conf/experiment/*.yaml reads them as `metric: ${metrics:<list>}`.
SWEEP_LISTS: dict[str, tuple[str, ...]] = {
    "paper_conditions": PAPER_CONDITIONS,
    "paper_detectors": PAPER_DETECTORS,
    "policy_aware_conditions": (*POLICY_AWARE_METRICS, ORACLE, NO_CURATION),
    # the paper's seven and the follow-up's gripper timing (its seven swap length for it)
    "length_detectors": (*PAPER_DETECTORS, "gripper_timing"),
    "followup_conditions": (*PAPER_DETECTORS, "gripper_timing", ORACLE, NO_CURATION),
}
LABELS: dict[str, str] = {name: cls.label for name, cls in METRICS.items()} | {
    ORACLE: "oracle (clean only)",
    NO_CURATION: "no curation",
}


def sweep_list(name: str) -> str:
    """One of `SWEEP_LISTS` as a sweep's comma-separated value (the `${metrics:...}` resolver)."""
    if name not in SWEEP_LISTS:
        raise ValueError(f"${{metrics:{name}}}: no such metric list; valid lists: {', '.join(SWEEP_LISTS)}")
    return ",".join(SWEEP_LISTS[name])


def family_of(metric: str) -> str:
    """The family of one detector; "reference" for `oracle` and `none`, which score nothing."""
    if metric in (ORACLE, NO_CURATION):
        return "reference"
    if metric not in METRICS:
        raise ValueError(f"unknown metric {metric!r}; valid names: {', '.join(sorted(METRICS))}")
    return METRICS[metric].family


def family(name: str) -> tuple[str, ...]:
    """The detectors of one family ("action-only", "state-aware", ...), in registry order."""
    return tuple(k for k, cls in METRICS.items() if cls.family == name)


def metric_named(name: str, **params: object) -> Metric:
    """A new instance of the metric registered as `name`, with `params` (validated by the metric)."""
    if name not in METRICS:
        raise ValueError(f"unknown metric {name!r}; valid names: {', '.join(sorted(METRICS))}")
    return METRICS[name](**params)


__all__ = [
    "CONDITIONS",
    "DETECTORS",
    "FAMILIES",
    "GripperTiming",
    "KNN",
    "LABELS",
    "METRICS",
    "NO_CURATION",
    "ORACLE",
    "OFFLINE_METRICS",
    "PAPER_CONDITIONS",
    "PAPER_DETECTORS",
    "PAPER_METRICS",
    "POLICY_AWARE_METRICS",
    "SWEEP_LISTS",
    "Alignment",
    "BCLoss",
    "DemInf",
    "DemoScore",
    "Ensemble",
    "Entropy",
    "EnvHandle",
    "IForest",
    "Length",
    "Metric",
    "MetricError",
    "PolicyDisagreement",
    "Smoothness",
    "auroc",
    "checked_scores",
    "family",
    "family_of",
    "metric_named",
    "per_defect_auroc",
    "register_metric",
    "roc_curve",
    "with_env",
]
