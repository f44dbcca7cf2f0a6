"""The search space of `study.fit`: the options each choice the paper leaves open can take.

Every list starts with `{}`: the study's own choice (reading `ours`), so the fitted
reading can always fall back to it. Options are what a reading's YAML writes:
metric options under `reading.metrics.<metric>`, pool options under `defects`.
"""

from __future__ import annotations

from itertools import product
from typing import Any

from study.metrics import PAPER_DETECTORS
from study.metrics.ensemble import DEFAULT_MEMBERS

Options = dict[str, Any]
NO_GRIPPER = [0, 1, 2, 3, 4, 5]  # the testbed's action columns less the gripper command (sim/env.py)
TRANSLATION = [0, 1, 2]

# Injector choices shape the pools, so each is a separate set of pools to score.
POOL_OPTIONS: list[Options] = [
    {},
    {"injection": "recorded"},
    {"release_steps": 3},
    {"injection": "recorded", "release_steps": 3},
]


def _grid(**axes: list[Any]) -> list[Options]:
    """Every combination of the axes, the first value of each being the default (left out)."""
    firsts = {name: values[0] for name, values in axes.items()}
    return [
        {k: v for k, v in zip(axes, values, strict=True) if v != firsts[k]}
        for values in product(*axes.values())
    ]


METRIC_OPTIONS: dict[str, list[Options]] = {
    "smoothness": [
        {},
        {"signal": "action_norm"},
        {"signal": "action_norm", "action_columns": NO_GRIPPER},
        {"signal": "action_norm", "action_columns": TRANSLATION},
    ],
    "entropy": _grid(action_columns=[None, NO_GRIPPER, TRANSLATION], sign=[1, -1], normalise=[False, True]),
    "length": [{}, {"kind": "action_path"}, {"kind": "action_path", "action_columns": NO_GRIPPER}],
    "iforest": _grid(
        features=["action_summary", "abs_action_summary"], standardise=[False, True], n_estimators=[200, 100]
    ),
    "knn": _grid(features=["trajectory", "state_summary", "state_action_summary"], k=[5, 10, 20]),
    "alignment": [{}, {"kind": "mean_state_cosine"}, {"n_points": 10}],
}

# The ensemble's own options; its members take the options chosen for them as metrics.
ENSEMBLE_OPTIONS: list[Options] = [
    {"combine": combine, **members}
    for combine in ("rank_mean", "zscore_mean", "weighted_raw")
    for members in (
        {},
        {"members": ["smoothness", "entropy", "length"]},
        {"members": ["smoothness", "length", "entropy"], "weights": [0.5, 0.3, 0.2]},
    )
]
ENSEMBLE_DEFAULT_MEMBERS = DEFAULT_MEMBERS  # the ensemble's own (study.metrics.ensemble)


def members_of(option: Options) -> tuple[str, ...]:
    return tuple(option.get("members", ENSEMBLE_DEFAULT_MEMBERS))


assert set(METRIC_OPTIONS) | {"ensemble"} == set(PAPER_DETECTORS)  # one owner: the registry's seven
