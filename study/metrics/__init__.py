"""The curation metrics by config name, and a builder that rejects unknown names.

`oracle` and `none` are not metrics (they read labels or skip curation) and
are handled by the runner, so they are absent here on purpose.
"""

from __future__ import annotations

from study.metrics.alignment import Alignment
from study.metrics.base import Metric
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


def build_metric(name: str, **params: object) -> Metric:
    """The metric registered as `name`, built with `params` (validated by the metric)."""
    if name not in METRICS:
        raise ValueError(f"unknown metric {name!r}; valid names: {', '.join(sorted(METRICS))}")
    return METRICS[name](**params)
