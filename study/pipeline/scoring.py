"""A process's memo of metric scores: each (pool, metric options) pair is scored once.

The batched launcher scores one pool's metrics side by side in one process, and the ensemble's
members are metrics of that same sweep (its isolation forest is the `iforest` job's: same options,
same seed). Scoring a pool is a pure function of the pool and the metric's options, so the second
job asking for the same pair gets the first one's scores, and the cost they took (`Scored.seconds`),
so a job's `score_seconds` stays what its metric costs. Only the study's own metrics are memoised
(their options are their dataclass fields), never one that runs the simulator (`needs_env`).
"""

from __future__ import annotations

import time
import weakref
from collections import OrderedDict
from dataclasses import asdict, dataclass, is_dataclass

import numpy as np
import torch

from study.data.demos import Dataset
from study.metrics import METRICS
from study.metrics.base import Metric, checked, checked_scores
from study.metrics.ensemble import Ensemble
from study.provenance import config_hash

RECENT_SCORES = 64  # (pool, metric) pairs a process keeps: a pool's metrics are scored side by side


@dataclass(frozen=True)
class Scored:
    """A pool's scores under one metric and the seconds computing them took."""

    scores: np.ndarray
    seconds: float


_memo: OrderedDict[tuple[int, str], tuple[weakref.ref[Dataset], Scored]] = OrderedDict()


def metric_key(metric: Metric) -> str | None:
    """What a study metric's scores depend on besides the pool: its class and options (and torch's
    thread count, which can change a reduction's order); None for a metric that is not memoised."""
    ours = type(metric) in METRICS.values() and is_dataclass(metric)
    if not ours or getattr(metric, "needs_env", False):
        return None
    return f"{type(metric).__qualname__}:{config_hash(asdict(metric))}:{torch.get_num_threads()}"


def scored(metric: Metric, dataset: Dataset) -> Scored:
    """`metric`'s checked scores of `dataset`'s views, from the memo where this process has them;
    an ensemble's members each through the memo, then combined."""
    if isinstance(metric, Ensemble):
        parts = [scored(member, dataset) for member in metric.member_metrics]
        started = time.perf_counter()
        scores = metric.combined([part.scores for part in parts])
        seconds = time.perf_counter() - started + sum(part.seconds for part in parts)
        return Scored(checked(metric.name, scores, dataset.ids), seconds)
    key = metric_key(metric)
    if key is None:
        return _score(metric, dataset)
    slot = (id(dataset), key)
    held = _memo.get(slot)
    if held is not None and held[0]() is dataset:  # the same pool object, not a new one at a reused id
        _memo.move_to_end(slot)
        return held[1]
    result = _score(metric, dataset)
    _memo[slot] = (weakref.ref(dataset), result)
    while len(_memo) > RECENT_SCORES:
        _memo.popitem(last=False)
    return result


def _score(metric: Metric, dataset: Dataset) -> Scored:
    started = time.perf_counter()
    scores = checked_scores(metric, dataset.views(), dataset.ids)  # every metric is order-invariant
    scores.setflags(write=False)  # shared by the jobs that ask for it
    return Scored(scores, time.perf_counter() - started)
