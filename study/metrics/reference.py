"""Where a fitted metric (neighbours, a forest, a mean path) takes its reference: the pool, or clean demos.

Every study metric fits on the pool it scores (`metric.fit_on=pool`, the default): it never learns
which demos are clean. The author's follow-up (arXiv 2606.10229) fits kNN, the isolation forest and
trajectory alignment on a separate set of clean demos instead (`fit_on=clean_set`): that set is
chosen by its labels, so it is the one exception to the label wall (docs/decisions.md, episode
length), taken only where a protocol names it. The job builds the set (`detection.clean_set` clean
demos drawn apart from the pool) and hands it over with `with_reference`, as it hands the simulator
to a metric that declares `needs_env`.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence

from study.data.demos import DemoView
from study.metrics.base import Metric, MetricError, require

FIT_ON = ("pool", "clean_set")


class ReferenceFit:
    """Mixin of a metric with a `fit_on` field: `reference(views)` is what it fits on."""

    fit_on: str

    def check_fit_on(self) -> None:
        require(self.fit_on in FIT_ON, "fit_on", self.fit_on, " | ".join(FIT_ON))

    @property
    def needs_clean_set(self) -> bool:
        return self.fit_on == "clean_set"

    def with_reference(self, views: Sequence[DemoView]) -> ReferenceFit:
        """A copy of this metric that fits on `views` (the clean set)."""
        bound = copy.copy(self)
        bound._reference = tuple(views)  # not a dataclass field: no part of the metric's options
        return bound

    def reference(self, views: Sequence[DemoView]) -> Sequence[DemoView]:
        """The demos to fit on: the scored ones, or the clean set handed over."""
        if not self.needs_clean_set:
            return views
        held = getattr(self, "_reference", None)
        if held is None:
            name = getattr(self, "name", "this metric")
            raise MetricError(
                f"metric.fit_on=clean_set but {name} was given no clean set: a study job builds one "
                "(detection.clean_set demos); an audit has none, use metric.fit_on=pool"
            )
        return held


def with_reference(metric: Metric, clean_set: Callable[[], Sequence[DemoView]]) -> Metric:
    """`metric` given the clean set if it fits on one (`clean_set()` is built only then)."""
    if not getattr(metric, "needs_clean_set", False):
        return metric
    return metric.with_reference(clean_set())  # type: ignore[attr-defined]
