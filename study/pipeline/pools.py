"""A process's contaminated pools: built once, cached on disk, kept in memory for consecutive jobs.

A pool is a pure function of its (regime, defects, testbed, episode end, size, seed): `pool_key`
is that tuple as a cache key, and `cached_pool` builds it or loads it from the cache folder. A
sweep runs one pool's jobs side by side, so a process keeps the last `RECENT_POOLS` in memory.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from study.data.cache import cached_dataset
from study.data.defects import HORIZON_END, DefectParams, RegimeConfig, make_dataset
from study.data.demos import Dataset
from study.provenance import config_hash
from study.testbed import EpisodeEnd, Testbed


def pool_key(
    regime: RegimeConfig,
    defects: DefectParams,
    testbed: Testbed,
    pool_size: int,
    seed: int,
    end: EpisodeEnd = HORIZON_END,
) -> dict[str, Any]:
    """Everything a contaminated pool depends on: its cache key."""
    return {
        "regime": asdict(regime),
        "defects": asdict(defects),
        **testbed.key(),
        **end.key(),
        "pool_size": pool_size,
        "seed": seed,
    }


RECENT_POOLS = 2  # pools a process keeps: a launcher runs one pool's jobs side by side
_recent_pools: OrderedDict[str, Dataset] = OrderedDict()


def cached_pool(
    regime: RegimeConfig,
    defects: DefectParams,
    testbed: Testbed,
    pool_size: int,
    seed: int,
    cache_dir: Path,
    end: EpisodeEnd = HORIZON_END,
) -> Dataset:
    """The pool of one (regime, seed) on a testbed: built, or loaded from `cache_dir`, once per
    process for consecutive uses of it."""
    key = pool_key(regime, defects, testbed, pool_size, seed, end)
    memo = config_hash({"cache_dir": str(cache_dir), **key})
    if memo in _recent_pools:
        _recent_pools.move_to_end(memo)
        return _recent_pools[memo]

    def build() -> Dataset:
        return make_dataset(regime, defects, testbed, pool_size, seed, end)

    # The file name's digest of `key` tells testbeds apart.
    dataset = cached_dataset(cache_dir, f"{regime.name}-seed{seed}", key, build)
    _recent_pools[memo] = dataset
    while len(_recent_pools) > RECENT_POOLS:
        _recent_pools.popitem(last=False)
    return dataset


CLEAN_SET = RegimeConfig("clean_set", [], 0.0)  # expert demos only: a fitted metric's reference
CLEAN_SET_TAG = 271_828  # mixed into the job seed: the clean set shares no random stream with the pool


def clean_set(
    defects: DefectParams,
    testbed: Testbed,
    size: int,
    seed: int,
    cache_dir: Path,
    end: EpisodeEnd = HORIZON_END,
) -> Dataset:
    """`size` clean demos on the job's testbed, drawn apart from its pool (`metric.fit_on=clean_set`)."""
    apart = int(np.random.SeedSequence([seed, CLEAN_SET_TAG]).generate_state(1)[0])
    return cached_pool(CLEAN_SET, defects, testbed, size, apart, cache_dir, end)
