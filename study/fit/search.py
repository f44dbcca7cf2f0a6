"""The exhaustive search over readings: 14 entries, one joint choice, and what no choice reaches.

Every reading is one index into the axes (pool option, one option per metric). An
entry (regime, metric) depends on a few of them: a metric's own option and the pool,
and for the ensemble its members' options too. Broadcasting each entry's deviation
from the paper over all the axes (about a million readings) makes the search,
the entries no reading reaches and the pairs no single reading satisfies exact.

The objective, decided before the search: the number of entries outside
+-`tolerance` of the paper's mean, then the summed absolute deviation.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
import pandas as pd

from study.fit.space import ENSEMBLE_OPTIONS, METRIC_OPTIONS, POOL_OPTIONS, Options, members_of
from study.fit.tables import MEMBERS, REGIMES, Tables
from study.report.reference import AUROC

AXES = ("pool", *MEMBERS, "ensemble", "knn", "alignment")
TOLERANCE = 0.05  # the criterion: an entry within +-0.05 of the paper's mean reproduces it
Entry = tuple[str, str]  # (regime, metric)


def entries() -> list[Entry]:
    """The 14 entries of Tables I-II, in the paper's metric order."""
    return [(r, m) for r in REGIMES for m in AUROC[r]]


def _sizes() -> tuple[int, ...]:
    opts = {**{m: len(o) for m, o in METRIC_OPTIONS.items()}, "ensemble": len(ENSEMBLE_OPTIONS)}
    return (len(POOL_OPTIONS), *(opts[a] for a in AXES[1:]))


def deviations(tables: Tables) -> dict[Entry, np.ndarray]:
    """Entry -> (mean AUROC over the fit seeds - the paper's), broadcastable over `AXES`."""
    sizes, out = _sizes(), {}
    for regime, metric in entries():
        r, paper = REGIMES.index(regime), AUROC[regime][metric].mean
        if metric == "ensemble":
            mean = tables.ensemble[..., r, :].mean(axis=-1)  # (P, O_s, O_e, O_l, O_i, O_ens)
            shape = (*mean.shape, 1, 1)
        else:
            mean = tables.member[metric][:, :, r, :].mean(axis=-1)  # (P, O_m)
            shape = [sizes[0]] + [1] * (len(AXES) - 1)
            shape[AXES.index(metric)] = mean.shape[1]
        out[(regime, metric)] = mean.reshape(shape) - paper
    return out


def loss(dev: dict[Entry, np.ndarray], tolerance: float = TOLERANCE) -> np.ndarray:
    """Entries outside the tolerance + summed |deviation| / 100, over every reading (the objective)."""
    total = np.zeros(_sizes())
    for d in dev.values():
        total = total + (np.abs(d) > tolerance) + np.abs(d) / 100
    return total


@dataclass
class Fit:
    index: dict[str, int]  # axis -> chosen option
    fitted: pd.DataFrame  # entry, paper, fit-seed mean, deviation, within
    unreachable: pd.DataFrame  # entries no reading brings within the tolerance, with the best reached
    conflicts: pd.DataFrame  # pairs each reachable alone, never together

    def reading(self) -> tuple[Options, dict[str, Options]]:
        """(defects options, metric -> options) of the chosen reading, as its YAML writes them."""
        metrics = {m: METRIC_OPTIONS[m][self.index[m]] for m in METRIC_OPTIONS}
        ensemble = dict(ENSEMBLE_OPTIONS[self.index["ensemble"]])
        if ensemble.get("combine") == "rank_mean":
            ensemble.pop("combine")
        members = {m: metrics[m] for m in members_of(ensemble) if metrics.get(m)}
        if members:
            ensemble["member_params"] = members
        return POOL_OPTIONS[self.index["pool"]], {
            k: v for k, v in (metrics | {"ensemble": ensemble}).items() if v
        }


def search(tables: Tables, tolerance: float = TOLERANCE) -> Fit:
    dev = deviations(tables)
    objective = loss(dev, tolerance)
    best = np.unravel_index(int(np.argmin(objective)), objective.shape)
    index = dict(zip(AXES, (int(i) for i in best), strict=True))
    rows = []
    for entry, d in dev.items():
        value = float(np.broadcast_to(d, objective.shape)[best])
        paper = AUROC[entry[0]][entry[1]].mean
        rows.append(
            {
                "regime": entry[0],
                "metric": entry[1],
                "paper": paper,
                "fit_mean": paper + value,
                "deviation": value,
            }
        )
    fitted = pd.DataFrame(rows).assign(within=lambda t: t["deviation"].abs() <= tolerance)
    return Fit(index, fitted, _unreachable(dev, tolerance), _conflicts(dev, objective.shape, tolerance))


def _unreachable(dev: dict[Entry, np.ndarray], tolerance: float) -> pd.DataFrame:
    rows = []
    for (regime, metric), d in dev.items():
        closest = float(d.flat[np.argmin(np.abs(d))])
        if abs(closest) > tolerance:
            paper = AUROC[regime][metric].mean
            rows.append({"regime": regime, "metric": metric, "paper": paper, "closest": paper + closest})
    return pd.DataFrame(rows, columns=["regime", "metric", "paper", "closest"])


def _conflicts(dev: dict[Entry, np.ndarray], shape: tuple[int, ...], tolerance: float) -> pd.DataFrame:
    reach = {e: np.abs(d) <= tolerance for e, d in dev.items()}
    rows = []
    for a, b in combinations([e for e, ok in reach.items() if ok.any()], 2):
        if not np.logical_and(np.broadcast_to(reach[a], shape), np.broadcast_to(reach[b], shape)).any():
            rows.append({"entry_a": "/".join(a), "entry_b": "/".join(b)})
    return pd.DataFrame(rows, columns=["entry_a", "entry_b"])


def option_effects(tables: Tables) -> pd.DataFrame:
    """What each choice moves alone: every entry's fit-seed mean with one axis set to one option and
    every other choice at ours. One row per (choice, option, regime, metric)."""
    dev = deviations(tables)
    rows = []
    for axis_k, axis in enumerate(AXES):
        n_options = _sizes()[axis_k]
        for option in range(n_options):
            index = tuple(option if k == axis_k else 0 for k in range(len(AXES)))
            for (regime, metric), d in dev.items():
                paper = AUROC[regime][metric].mean
                value = float(np.broadcast_to(d, _sizes())[index])
                rows.append(
                    {
                        "choice": axis,
                        "option": _describe(axis, option),
                        "regime": regime,
                        "metric": metric,
                        "fit_mean": paper + value,
                        "paper": paper,
                    }
                )
    return pd.DataFrame(rows)


def _describe(axis: str, option: int) -> str:
    """An option as its YAML reads ("ours" for the study's own choice)."""
    if axis == "pool":
        chosen = POOL_OPTIONS[option]
    elif axis == "ensemble":
        chosen = ENSEMBLE_OPTIONS[option]
    else:
        chosen = METRIC_OPTIONS[axis][option]
    chosen = {k: v for k, v in chosen.items() if not (k == "combine" and v == "rank_mean")}
    return ", ".join(f"{k}={v}" for k, v in chosen.items()) or "ours"
