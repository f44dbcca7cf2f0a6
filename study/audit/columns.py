"""Which state columns an audit's metric reads by position, and a warning when they may be the wrong ones.

Most metrics read whole states and actions. Smoothness (and the ensemble, through
its smoothness member) reads the end-effector position from fixed state columns,
`ee_columns` ([0, 1, 2] by default): the study's layout, where a user's dataset may
hold joint angles instead. The audit names the columns it read, and warns when no
state feature or column name says end effector.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from study.data.formats import Episodes
from study.metrics import Metric
from study.metrics.ensemble import Ensemble
from study.metrics.gripper_timing import GripperTiming

# eef / ee / end_effector / tcp / gripper pose as a word of a feature or column name: robomimic's
# robot0_eef_pos, the study's ee_pos_x, LeRobot's observation.ee_pose or tcp_pose.
GRIPPER = re.compile(r"gripper|closure|finger", re.IGNORECASE)  # a column gripper timing can read
END_EFFECTOR = re.compile(r"(^|[^a-z])(eef|ee|end_?effector|tcp)([^a-z]|$)", re.IGNORECASE)


def ee_columns(metric: Metric) -> tuple[int, ...] | None:
    """The state columns read as the end-effector position, or None for a metric that reads none."""
    if getattr(metric, "ee_columns", None) is not None:
        return tuple(int(c) for c in metric.ee_columns)
    if isinstance(metric, Ensemble) and "smoothness" in metric.members:
        return (0, 1, 2)  # the ensemble builds its smoothness member with the default columns
    return None


def column_names(episodes: Episodes) -> tuple[str, ...]:
    """One name per state column: the format's, else `state[i]`."""
    width = episodes.states[0].shape[1]
    return episodes.state_names or tuple(f"state[{i}]" for i in range(width))


def reads(metric: Metric, episodes: Episodes) -> dict[str, object] | None:
    """What the metric reads by position: {"ee_columns": [...], "ee_names": [...]}, or None."""
    columns = ee_columns(metric)
    if columns is None:
        return None
    names = column_names(episodes)
    return {"ee_columns": list(columns), "ee_names": [names[c] for c in columns if c < len(names)]}


def warnings(name: str, metric: Metric, episodes: Episodes) -> list[str]:
    """A warning when the end-effector columns come from a state that names no end effector, or when
    gripper timing's closure column is named and names no gripper."""
    return _ee_warnings(name, metric, episodes) + _gripper_warnings(name, metric, episodes)


def _gripper_warnings(name: str, metric: Metric, episodes: Episodes) -> list[str]:
    """Gripper timing thresholds a 0-1 closure read from `state_column`: where the dataset names its
    gripper columns and that one is not among them (JIGSAWS's column 6 is a rotation entry), say so."""
    if not isinstance(metric, GripperTiming) or metric.signal != "state":
        return []
    names = episodes.state_names
    grippers = [f"{i} ({n})" for i, n in enumerate(names) if GRIPPER.search(n)]
    if not grippers or metric.state_column >= len(names) or GRIPPER.search(names[metric.state_column]):
        return []  # no named gripper to compare with, or the column is one
    return [
        f"{name} reads state column {metric.state_column} ({names[metric.state_column]}) as a 0-1 gripper "
        f"closure, but the gripper columns are {', '.join(grippers)}: choose one with "
        f"metric.state_column (an angle is no closure: map a command with signal=action, action_open and "
        "action_closed; docs/jigsaws.md)"
    ]


def _ee_warnings(name: str, metric: Metric, episodes: Episodes) -> list[str]:
    read = reads(metric, episodes)
    if read is None or _names_end_effector([*episodes.state_features, *read["ee_names"]]):
        return []
    fix = (
        "choose them with metric.ee_columns=[...]"
        if name == "smoothness"
        else "its smoothness member reads columns 0-2: put end-effector features first (dataset.state)"
    )
    return [
        f"{name} reads state columns {read['ee_columns']} ({', '.join(read['ee_names'])}) as the "
        "end-effector position, but no state feature names an end effector "
        f"({' + '.join(episodes.state_features)}): if these are joint angles its scores mean little; {fix}"
    ]


def _names_end_effector(names: Sequence[str]) -> bool:
    return any(END_EFFECTOR.search(n.replace(".", "_").split("/")[-1]) for n in names)
