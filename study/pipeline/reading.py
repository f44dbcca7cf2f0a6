"""A reading of the paper: one value for every choice it leaves open (`conf/reading/`).

A reading sets injector and simulator options directly (`defects.*`, `sim.*`, in its
`# @package _global_` file) and metric options per metric name under
`reading.metrics.<name>`, since a job composes only one metric. `metric_config` is
that metric's composed config with the reading's options for it on top.

- `ours` (the default): the study's own choices, made for physical sense; sets nothing.
- `author_code`: the definitions of the seed paper's public code, less its label reads.
- `paper_fit`: found by `python -m study.fit` on the paper's detection tables only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from omegaconf import DictConfig, OmegaConf

from study.checks import ConfigError

OURS = "ours"


@dataclass
class ReadingConfig:
    """Which reading a job uses, whether it was fitted, and its options per metric name."""

    name: str = OURS
    fitted: bool = False  # True: found by a search on the paper's detection tables (study.fit)
    metrics: dict[str, Any] = field(default_factory=dict)


def explicit_metric_keys(overrides: Sequence[str]) -> list[str]:
    """The metric options a command line sets by key (`metric.k=3`, `+metric.k=3` -> `k`)."""
    keys = []
    for override in overrides:
        key = override.partition("=")[0].lstrip("+")
        if key.startswith("metric.") and "=" in override:
            keys.append(key.removeprefix("metric."))
    return keys


def metric_config(
    metric: DictConfig, reading: DictConfig, known: tuple[str, ...], explicit: Sequence[str] = ()
) -> DictConfig:
    """`metric` with `reading.metrics[metric.name]` merged on top, then the options in `explicit` (set
    on the command line) back to the user's values: a reading fills in the paper's open choices, it
    never overrides what the user asked for (the folder is labelled by that, too). Names outside
    `known` are rejected."""
    unknown = sorted(set(reading.metrics) - set(known))
    if unknown:
        raise ConfigError(
            f"reading.metrics has options for unknown metric(s) {unknown} in reading {reading.name!r}; "
            f"known: {', '.join(known)}"
        )
    options = reading.metrics.get(str(metric.name))
    if options is None:
        return metric
    merged = metric.copy()
    OmegaConf.set_struct(merged, False)  # a reading may set an option the metric's YAML leaves at its default
    merged.merge_with(options)
    absent = object()
    for key in explicit:
        value = OmegaConf.select(metric, key, default=absent)
        if value is not absent:  # only this metric's own keys: another job's override is no option of it
            OmegaConf.update(merged, key, value, merge=False)
    return merged
