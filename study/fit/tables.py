"""Every candidate option's detection AUROC on the fit seeds, computed in-process.

`member[m]` is (pool option, metric option, regime, seed) for each metric but the
ensemble; `ensemble` is (pool, smoothness, entropy, length, iforest option, ensemble
option, regime, seed): the ensemble's members take the options chosen for them as
metrics, so the ensemble is scored for every combination, from cached member scores.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import product
from pathlib import Path

import numpy as np
from scipy.stats import rankdata

from study.fit import compose
from study.fit.space import ENSEMBLE_OPTIONS, METRIC_OPTIONS, POOL_OPTIONS, members_of
from study.metrics.ensemble import DEFAULT_MEMBERS, Ensemble
from study.pipeline.config import composed, hydra_session
from study.progress import progress

REGIMES = ("subtle", "structural")
MEMBERS = DEFAULT_MEMBERS  # the ensemble's default members (study.metrics.ensemble): the fit's axis order


def fast_auroc(scores: np.ndarray, clean: np.ndarray) -> float:
    """Mann-Whitney AUROC (clean = positive, ties half): `detection.auroc` without sklearn's overhead."""
    ranks = rankdata(scores)
    n_pos = int(clean.sum())
    return float((ranks[clean].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * (len(scores) - n_pos)))


@dataclass
class Tables:
    member: dict[str, np.ndarray]  # metric -> (P, O_m, R, S)
    ensemble: np.ndarray  # (P, O_s, O_e, O_l, O_i, O_ens, R, S)
    seeds: tuple[int, ...]


def auroc_tables(seeds: Sequence[int], cache_dir: Path, overrides: Sequence[str] = ()) -> Tables:
    """Score every pool option x metric option on `seeds` (both regimes)."""
    shape = (len(POOL_OPTIONS), len(REGIMES), len(seeds))
    member = {m: np.empty((shape[0], len(o), *shape[1:])) for m, o in METRIC_OPTIONS.items()}
    ens_axes = [len(METRIC_OPTIONS[m]) for m in MEMBERS]
    ensemble = np.empty((shape[0], *ens_axes, len(ENSEMBLE_OPTIONS), *shape[1:]))
    with hydra_session():
        sources = {r: compose.PoolSource(composed([f"regime={r}", *overrides]), cache_dir) for r in REGIMES}
        configs = {m: composed([f"metric={m}", *overrides]) for m in [*METRIC_OPTIONS, "ensemble"]}
    bar = progress(total=int(np.prod(shape)), desc="fit: score every option")
    for (p, pool_option), (r, regime), (s, seed) in product(
        enumerate(POOL_OPTIONS), enumerate(REGIMES), enumerate(seeds)
    ):
        pool = sources[regime].pool(seed, pool_option)
        views, clean = pool.views(), compose.is_clean(pool)
        scores = {}
        for m, options in METRIC_OPTIONS.items():
            params = compose.metric_params(configs[m], seed)
            scores[m] = [compose.build(params, o).score(views) for o in options]
            member[m][p, :, r, s] = [fast_auroc(x, clean) for x in scores[m]]
        ens_params = compose.metric_params(configs["ensemble"], seed)
        _ensemble_cell(ensemble[p, ..., r, s], ens_params, scores, clean)
        bar.update()
    bar.close()
    return Tables(member, ensemble, tuple(seeds))


def _ensemble_cell(
    out: np.ndarray, params: dict, scores: dict[str, list[np.ndarray]], clean: np.ndarray
) -> None:
    """AUROC of every (member options, ensemble option) of one pool into `out` (O_s, O_e, O_l, O_i, O_ens)."""
    for k, option in enumerate(ENSEMBLE_OPTIONS):
        combiner = Ensemble(**{key: v for key, v in params.items() if key != "_target_"} | option)
        members = members_of(option)
        parts = {m: [combiner.transformed(x) for x in scores[m]] for m in members}  # once per option
        axes = [range(len(scores[m])) if m in members else [0] for m in MEMBERS]
        for pick in product(*axes):
            chosen = dict(zip(MEMBERS, pick, strict=True))
            value = fast_auroc(combiner.weighted([parts[m][chosen[m]] for m in members]), clean)
            index = tuple(slice(None) if m not in members else chosen[m] for m in MEMBERS)
            out[index + (k,)] = value  # a non-member's option does not change the ensemble
