"""Stage 3, the curation metrics: one scorer per file, registered here by config name.

This module owns the names: `DETECTORS` (the audited metrics, in the paper's
order), `CONDITIONS` (those plus `oracle` and `none`, which read labels or skip
curation and are handled by the runner), each metric's display label and family.
"""

from __future__ import annotations

from study.metrics.alignment import Alignment
from study.metrics.base import Metric, MetricError, checked_scores
from study.metrics.detection import auroc, per_defect_auroc, roc_curve
from study.metrics.ensemble import Ensemble
from study.metrics.entropy import Entropy
from study.metrics.iforest import IForest
from study.metrics.knn import KNN
from study.metrics.length import Length
from study.metrics.smoothness import Smoothness

METRICS: dict[str, type] = {
    "smoothness": Smoothness,
    "entropy": Entropy,
    "length": Length,
    "iforest": IForest,
    "ensemble": Ensemble,
    "knn": KNN,
    "alignment": Alignment,
}
ORACLE, NO_CURATION = "oracle", "none"
DETECTORS: tuple[str, ...] = tuple(METRICS)
CONDITIONS: tuple[str, ...] = (*DETECTORS, ORACLE, NO_CURATION)
FAMILIES: tuple[str, ...] = ("action-only", "state-aware")
LABELS: dict[str, str] = {name: cls.label for name, cls in METRICS.items()} | {
    ORACLE: "oracle (clean only)",
    NO_CURATION: "no curation",
}


def family(name: str) -> tuple[str, ...]:
    """The detectors of one family ("action-only", "state-aware", ...), in registry order."""
    return tuple(k for k, cls in METRICS.items() if cls.family == name)


def build_metric(name: str, **params: object) -> Metric:
    """The metric registered as `name`, built with `params` (validated by the metric)."""
    if name not in METRICS:
        raise ValueError(f"unknown metric {name!r}; valid names: {', '.join(sorted(METRICS))}")
    return METRICS[name](**params)


__all__ = [
    "CONDITIONS",
    "DETECTORS",
    "FAMILIES",
    "LABELS",
    "METRICS",
    "NO_CURATION",
    "ORACLE",
    "Metric",
    "MetricError",
    "auroc",
    "build_metric",
    "checked_scores",
    "family",
    "per_defect_auroc",
    "roc_curve",
]
