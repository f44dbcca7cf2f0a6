"""How a job's metric sees its pool's lengths, and what its detection reports about them.

`detection.length_control=truncate` shows every metric only the first `detection.truncate_t`
steps of each demo (a shorter demo whole), the follow-up study's control (arXiv 2606.10229): a
metric can then not tell defective demos by their running longer. Whatever the control, every
metric job reports how its scores follow length (`study.metrics.confound`): beside the AUROC,
the AUROC within length strata, the Spearman of score with length and its severity, and under
truncation the honest ceiling (the share of defective demos changed inside the window).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from study.checks import ConfigError
from study.data.demos import Dataset, Demo, DemoView
from study.metrics import confound

LENGTH_CONTROLS = ("none", "truncate")
AUTO = "auto"  # truncate_t: the shortest demo that passed its success test


@dataclass
class DetectionConfig:
    """`detection` in conf/config.yaml: what a metric is shown of each demo's length."""

    length_control: str = "none"  # none: whole demos; truncate: the first truncate_t steps of each
    truncate_t: int | str | None = None  # steps a truncating metric sees (>= 2), or auto; with truncate
    clean_set: int = 50  # clean demos a metric with fit_on=clean_set fits on (the follow-up's 50)

    def __post_init__(self) -> None:
        if self.length_control not in LENGTH_CONTROLS:
            raise ConfigError(
                f"detection.length_control={self.length_control!r} is out of range: allowed "
                f"{' | '.join(LENGTH_CONTROLS)}"
            )
        t = self.truncate_t
        steps = isinstance(t, int) and not isinstance(t, bool) and t >= 2
        if not (t is None or t == AUTO or steps):
            raise ConfigError(
                f"detection.truncate_t={t!r} is out of range: allowed integers >= 2 (steps), or {AUTO} "
                "(the shortest demo that passed its success test)"
            )
        size = self.clean_set
        if isinstance(size, bool) or not isinstance(size, int) or size < 2:
            raise ConfigError(f"detection.clean_set={size!r} is out of range: allowed integers >= 2")
        if self.length_control == "none" and t is not None:
            raise ConfigError(
                f"detection.truncate_t={t} has no effect under detection.length_control=none: add "
                "detection.length_control=truncate, or drop detection.truncate_t"
            )
        if self.length_control == "truncate" and t is None:
            raise ConfigError(
                "detection.length_control=truncate needs detection.truncate_t=<steps>, for example "
                "the shortest successful demo's length"
            )

    @property
    def window(self) -> int | str | None:
        """The steps each metric sees (`auto` until a pool resolves it), or None for whole demos."""
        return self.truncate_t if self.length_control == "truncate" else None

    def steps(self, demos: tuple[Demo, ...] | list[Demo]) -> int | None:
        """The window in steps for this pool: `auto` is the shortest demo whose recording passed the
        testbed's success test (no defect label read), None for whole demos."""
        if self.window != AUTO:
            return self.window  # type: ignore[return-value]  # an int or None here
        if any(d.succeeded is None for d in demos):
            raise ConfigError(
                f"detection.truncate_t={AUTO} needs to know which demos passed their success test, and "
                "these demos do not record it: give the steps, detection.truncate_t=<steps>"
            )
        passed = [d.length for d in demos if d.succeeded]
        if not passed:
            raise ConfigError(
                f"detection.truncate_t={AUTO}: no demo of the pool passed its success test: give the "
                "steps, detection.truncate_t=<steps>"
            )
        return max(2, min(passed))


def check_window(t: int, longest: int) -> None:
    """Refuse a window longer than every demo: truncating would then change nothing."""
    if t > longest:
        raise ConfigError(
            f"detection.truncate_t={t} is longer than every demo (the longest has {longest} steps): "
            f"choose at most {longest}"
        )


def truncated_views(views: list[DemoView], t: int | None) -> list[DemoView]:
    """Each view's first `t` steps (a shorter one whole); the views themselves for t = None."""
    if t is None:
        return views
    check_window(t, max(v.length for v in views))
    return [v if v.length <= t else DemoView(v.states[:t], v.actions[:t]) for v in views]


def truncated_demos(demos: list[Demo] | tuple[Demo, ...], t: int) -> list[Demo]:
    """Each demo's first `t` steps (a shorter one whole); refuses a `t` longer than every demo."""
    check_window(t, max(d.length for d in demos))
    return [
        demo
        if demo.length <= t
        else replace(
            demo, states=demo.states[:t], observations=demo.observations[:t], actions=demo.actions[:t]
        )
        for demo in demos
    ]


_truncated: dict[tuple[int, int], tuple[weakref.ref[Dataset], Dataset]] = {}


def shown_pool(dataset: Dataset, config: DetectionConfig) -> Dataset:
    """The pool as the metric sees it: itself, or its demos truncated (one object per pool and
    window in a process, so a pool's metrics share the scoring memo as they do untruncated)."""
    t = config.steps(dataset.demos)
    if t is None:
        return dataset
    held = _truncated.get((id(dataset), t))
    if held is not None and held[0]() is dataset:
        return held[1]
    shown = Dataset(tuple(truncated_demos(dataset.demos, t)), dataset.labels)
    _truncated[(id(dataset), t)] = (weakref.ref(dataset), shown)
    return shown


def length_fields(
    scores: np.ndarray, dataset: Dataset, config: DetectionConfig, labelled: bool
) -> dict[str, Any]:
    """The result keys on length: `auroc_length_matched`, `length_spearman`, `length_confound`,
    `truncate_t`, `defects_in_window` and `honest_ceiling`, with `length_notes` giving the reason
    for each that is None. `labelled`: the job detects (both classes, a metric that scores)."""
    lengths = np.array([d.length for d in dataset.demos])
    notes: dict[str, str] = {}
    spearman = confound.length_spearman(scores, lengths) if labelled else confound.Diagnostic(None, "")
    matched = (
        confound.length_matched_auroc(scores, dataset.labels.is_clean(dataset.ids), lengths)
        if labelled
        else confound.Diagnostic(None, "")
    )
    for key, diagnostic in (("length_spearman", spearman), ("auroc_length_matched", matched)):
        if diagnostic.value is None:
            notes[key] = diagnostic.reason or "nothing to detect (one class, or a metric that scores none)"
    window = config.steps(dataset.demos)
    fields: dict[str, Any] = {
        "auroc_length_matched": matched.value,
        "length_spearman": spearman.value,
        "length_confound": confound.confound_severity(spearman),
        "truncate_t": window,
        "defects_in_window": None,
        "honest_ceiling": None,
    }
    if window is not None and labelled:
        defective = [dataset.labels[i] for i in dataset.ids if not dataset.labels[i].is_clean]
        p, ceiling = confound.honest_ceiling(np.array([label.start < window for label in defective]))
        fields |= {"defects_in_window": p, "honest_ceiling": ceiling}
    return fields | {"length_notes": notes}
