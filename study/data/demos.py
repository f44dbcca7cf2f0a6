"""Demonstrations, the read-only view metrics see, and the separate label table.

The label wall: `Demo` carries no defect information at all, and `DemoView`
(what a curation metric receives) exposes only states and actions. Defect
labels live in `LabelTable`, keyed by demo id, and only the detection audit,
the oracle and the recording ever open it.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

CLEAN = "clean"


def _frozen(array: np.ndarray) -> np.ndarray:
    out = np.array(array, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out


class DemoView:
    """States (T, d_s) and actions (T, d_a) of one demonstration, read-only.

    Any simulator or robot log makes a valid view: the only requirement is two
    2-D arrays with the same number of rows (T >= 1). `__slots__` keeps the
    view from growing other attributes.
    """

    __slots__ = ("_states", "_actions")

    def __init__(self, states: np.ndarray, actions: np.ndarray) -> None:
        states, actions = np.asarray(states), np.asarray(actions)
        if states.ndim != 2 or actions.ndim != 2:
            raise ValueError(
                f"a demo view needs 2-D states and actions, got shapes {states.shape} and {actions.shape}"
            )
        if len(states) != len(actions) or len(states) == 0:
            raise ValueError(
                "states and actions must have the same number T >= 1 of rows, "
                f"got {len(states)} and {len(actions)}"
            )
        self._states = _frozen(states)
        self._actions = _frozen(actions)

    @property
    def states(self) -> np.ndarray:
        return self._states

    @property
    def actions(self) -> np.ndarray:
        return self._actions

    @property
    def length(self) -> int:
        return len(self._states)

    def __repr__(self) -> str:
        return f"DemoView(T={self.length}, d_s={self._states.shape[1]}, d_a={self._actions.shape[1]})"


@dataclass(frozen=True)
class Demo:
    """One recorded episode. `observations` are what the policy learns from."""

    demo_id: str
    states: np.ndarray  # (T, STATE_DIM) physical configuration
    observations: np.ndarray  # (T, OBS_DIM) policy inputs, noisy object estimate
    actions: np.ndarray  # (T, ACTION_DIM) executed actions
    succeeded: bool | None = None  # the task's success test passed within the recording (None: unknown)

    @property
    def length(self) -> int:
        return len(self.actions)

    def view(self) -> DemoView:
        return DemoView(self.states, self.actions)


@dataclass(frozen=True)
class DefectLabel:
    """The hidden truth about one demo: which injector touched it, and where."""

    defect: str  # injector name or CLEAN
    start: int = 0  # first affected step (inclusive)
    stop: int = 0  # last affected step (exclusive); 0..0 for clean demos
    params: Mapping[str, float] = field(default_factory=dict)

    @property
    def is_clean(self) -> bool:
        return self.defect == CLEAN


class LabelTable(Mapping[str, DefectLabel]):
    """Defect labels keyed by demo id, never by position."""

    def __init__(self, labels: Mapping[str, DefectLabel]) -> None:
        self._labels = dict(labels)

    def __getitem__(self, demo_id: str) -> DefectLabel:
        try:
            return self._labels[demo_id]
        except KeyError:
            raise KeyError(f"no label for demo id {demo_id!r}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._labels)

    def __len__(self) -> int:
        return len(self._labels)

    def is_clean(self, demo_ids: list[str]) -> np.ndarray:
        """(n,) bool, clean = True, in the order of `demo_ids`."""
        return np.array([self[i].is_clean for i in demo_ids], dtype=bool)

    def defects(self, demo_ids: list[str]) -> list[str]:
        return [self[i].defect for i in demo_ids]


@dataclass(frozen=True)
class Dataset:
    """A pool of demos plus, kept apart, their labels."""

    demos: tuple[Demo, ...]
    labels: LabelTable

    def __post_init__(self) -> None:
        ids = [d.demo_id for d in self.demos]
        if len(set(ids)) != len(ids):
            raise ValueError("demo ids must be unique")
        if set(ids) != set(self.labels):
            raise ValueError("the label table must hold exactly one label per demo id")

    @property
    def ids(self) -> list[str]:
        return [d.demo_id for d in self.demos]

    def views(self) -> list[DemoView]:
        return [d.view() for d in self.demos]

    def by_id(self, demo_ids: list[str]) -> list[Demo]:
        index = {d.demo_id: d for d in self.demos}
        return [index[i] for i in demo_ids]

    def save(self, path: Path) -> None:
        """Write one .npz (ragged arrays concatenated, with offsets) to exactly `path`."""
        lengths = np.array([d.length for d in self.demos])
        labels = [self.labels[i] for i in self.ids]
        with open(path, "wb") as file:  # a file object: np.savez appends no ".npz" to the name
            np.savez(
                file,
                ids=np.array(self.ids),
                lengths=lengths,
                states=np.concatenate([d.states for d in self.demos]),
                observations=np.concatenate([d.observations for d in self.demos]),
                actions=np.concatenate([d.actions for d in self.demos]),
                defect=np.array([lab.defect for lab in labels]),
                start=np.array([lab.start for lab in labels]),
                stop=np.array([lab.stop for lab in labels]),
                params=np.array([repr(dict(lab.params)) for lab in labels]),
                succeeded=np.array([-1 if d.succeeded is None else int(d.succeeded) for d in self.demos]),
            )

    @classmethod
    def load(cls, path: Path) -> Dataset:
        with np.load(path, allow_pickle=False) as f:
            ids = [str(i) for i in f["ids"]]
            bounds = np.concatenate([[0], np.cumsum(f["lengths"])])
            states, obs, actions = f["states"], f["observations"], f["actions"]
            older = np.full(len(ids), -1)  # a pool saved before success was recorded: unknown
            known = f["succeeded"] if "succeeded" in f.files else older
            demos = tuple(
                Demo(i, states[a:b], obs[a:b], actions[a:b], None if k < 0 else bool(k))
                for i, a, b, k in zip(ids, bounds[:-1], bounds[1:], known, strict=True)
            )
            labels = {
                i: DefectLabel(str(d), int(s), int(e), _parse_params(str(p)))
                for i, d, s, e, p in zip(ids, f["defect"], f["start"], f["stop"], f["params"], strict=True)
            }
        return cls(demos, LabelTable(labels))


def _parse_params(text: str) -> dict[str, float]:
    value = ast.literal_eval(text)
    if not isinstance(value, dict):
        raise ValueError(f"corrupt label params {text!r}")
    return {str(k): float(v) for k, v in value.items()}
