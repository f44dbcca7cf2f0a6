"""Job configs composed as `python -m study.run` composes them, for in-process scoring.

The fit and its held-out check build each metric and pool from the same `conf/` files
(`study.pipeline.config.composed`, inside one `hydra_session`) and the same `metric_config` a job
uses, so a reading's numbers here are its jobs' numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from study.data.demos import Dataset
from study.metrics import DETECTORS
from study.metrics.base import Metric
from study.pipeline.pools import cached_pool
from study.pipeline.reading import metric_config
from study.testbed import make_testbed


@dataclass(frozen=True)
class PoolSource:
    """Builds the pools of one composed (regime, reading) config, with extra injector options."""

    cfg: DictConfig
    cache_dir: Path

    def pool(self, seed: int, defects: dict[str, Any] | None = None) -> Dataset:
        typed = OmegaConf.to_object(self.cfg)
        params = replace(typed.defects, **(defects or {}))
        size = typed.scale.pool_size
        testbed = make_testbed(typed.testbed, typed.sim, typed.task)
        return cached_pool(typed.regime, params, testbed, size, seed, self.cache_dir, typed.testbed.end)


def metric_params(cfg: DictConfig, seed: int) -> dict[str, Any]:
    """The job's metric config (its reading's options applied) resolved for `seed`, as plain values."""
    cfg = cfg.copy()
    cfg.seed = seed
    return OmegaConf.to_container(metric_config(cfg.metric, cfg.reading, DETECTORS), resolve=True)


def build(params: dict[str, Any], options: dict[str, Any] | None = None) -> Metric:
    """The metric of `params` with `options` on top."""
    return instantiate({**params, **(options or {})}, _convert_="all")


def is_clean(pool: Dataset) -> np.ndarray:
    return np.asarray(pool.labels.is_clean(pool.ids), dtype=bool)
