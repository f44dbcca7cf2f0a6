"""robomimic HDF5 datasets, read and written with h5py (no `robomimic` package).

The layout (robomimic docs, "Dataset Structure"):

    data                      group; attributes `total` (state-action samples in all) and `env_args` (JSON:
                              env_name, type, env_kwargs)
    data/demo_N               one group per trajectory; attribute `num_samples`
    data/demo_N/actions       (N, A) actions         data/demo_N/rewards   (N,)   data/demo_N/dones  (N,)
    data/demo_N/states        (N, D) raw simulator states (dummy values outside robosuite)
    data/demo_N/obs/<key>     (N, ...) one dataset per observation key; next_obs/<key> the same, one step on
    mask/<filter_key>         1-D array of demo names (bytes): a named subset of the demos

robomimic orders demos by the integer in their name; so do we. A state is the
concatenation of `obs/<key>` datasets (every low-dimensional one, sorted by
key, unless chosen by name); images (3 or more dimensions) are skipped.
"""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from study.atomic import atomic_path
from study.data.formats.episodes import Episodes, as_columns, check_episode, dataset_error, feature_list

log = logging.getLogger("study.data")
DEMO = re.compile(r"^demo_(\d+)$")
DEFAULT_ACTION = "actions"
OBS = "obs"


# ---------------------------------------------------------------- reading


def read_robomimic(
    path: Path | str,
    state: str | Sequence[str] | None = None,
    action: str | Sequence[str] | None = None,
    fps: float | None = None,
) -> Episodes:
    """Every demo of the robomimic file at `path`; state and action datasets named relative to a demo.

    `fps` given: the file's own rate (env_args' control_freq) is not read.
    """
    path = Path(path)
    with _open(path) as f:
        names = demo_names(f, path)
        check_masks(f, path, names)
        first = f["data"][names[0]]
        # The default obs list is only looked for when no state is named: a file without obs/
        # (robosuite's raw demo.hdf5) is read with dataset.state=states.
        state_keys = (
            feature_list(state, []) if state is not None else tuple(_low_dim_obs(first, path, names[0]))
        )
        action_keys = feature_list(action, [DEFAULT_ACTION])
        what = (" + ".join(state_keys), " + ".join(action_keys))
        states, actions = [], []
        for name in names:
            demo = f["data"][name]
            s = _concatenated(demo, state_keys, path, name)
            a = _concatenated(demo, action_keys, path, name)
            check_episode(path, name, s, a, what)
            samples = demo.attrs.get("num_samples")
            if samples is not None and int(samples) != len(a):
                raise dataset_error(
                    path,
                    f"attribute num_samples is {int(samples)} but {what[1]} has {len(a)} steps",
                    "set num_samples to the number of steps (robomimic reads it to index samples)",
                    name,
                )
            states.append(s)
            actions.append(a)
        if fps is None:
            fps = _control_freq(path, f["data"].attrs.get("env_args"))
        state_names = _column_names(first, state_keys, states[0].shape[1])
        action_names = _column_names(first, action_keys, actions[0].shape[1])
    return Episodes(
        source=path,
        format="robomimic",
        ids=tuple(names),
        indices=tuple(demo_index(n) for n in names),
        states=tuple(states),
        actions=tuple(actions),
        state_features=state_keys,
        action_features=action_keys,
        action_names=action_names,
        fps=fps,
        state_names=state_names,
    )


def _column_names(demo: h5py.Group, keys: Sequence[str], width: int) -> tuple[str, ...]:
    """One name per column: `key` for a 1-column dataset, `key[i]` for each column of a wider one."""
    names = []
    for key in keys:
        shape = demo[key].shape
        columns = int(np.prod(shape[1:])) if len(shape) > 1 else 1
        names += [key] if columns == 1 else [f"{key}[{i}]" for i in range(columns)]
    return tuple(names) if len(names) == width else tuple(f"state[{i}]" for i in range(width))


def _open(path: Path) -> h5py.File:
    if path.is_dir():
        raise dataset_error(
            path, "a folder, not a file", "point dataset.path at a robomimic .hdf5 file inside it"
        )
    if not path.is_file():
        raise dataset_error(path, "missing file", "point dataset.path at a robomimic .hdf5 file")
    try:
        return h5py.File(path, "r")
    except OSError as err:
        raise dataset_error(
            path, f"not a readable HDF5 file ({err})", "point dataset.path at a robomimic .hdf5 file"
        ) from None


def demo_index(name: str) -> int:
    return int(DEMO.match(name).group(1))


def demo_names(f: h5py.File, path: Path) -> list[str]:
    """The `data/demo_N` groups, ordered by N; a `demo_N` that is not a group is an error."""
    if "data" not in f or not isinstance(f["data"], h5py.Group):
        raise dataset_error(
            path, "no group 'data'", "a robomimic file keeps its trajectories under data/demo_N"
        )
    names = sorted((k for k in f["data"] if DEMO.match(k)), key=demo_index)
    if not names:
        raise dataset_error(
            path, "no data/demo_N groups", "a robomimic file keeps its trajectories under data/demo_N"
        )
    twins = [(a, b) for a, b in zip(names, names[1:], strict=False) if demo_index(a) == demo_index(b)]
    if twins:  # demo_1 and demo_01: one index, two demos; an episode index would name either
        a, b = twins[0]
        raise dataset_error(
            path,
            f"data/{a} and data/{b} are both demo index {demo_index(a)}"
            + (f" ({len(twins)} such pairs)" if len(twins) > 1 else ""),
            "rename or delete one of them: each demo_N needs its own N",
        )
    for name in names:
        if not isinstance(f["data"][name], h5py.Group):
            raise dataset_error(
                path,
                f"data/{name} is a dataset, not a group of datasets",
                "a demo is a group holding actions, states and obs/<key>: repair or delete it",
                name,
            )
    return names


def check_masks(f: h5py.File, path: Path, names: Sequence[str]) -> None:
    """Every mask/<filter_key> lists demos the file has: a deleted demo leaves masks robomimic trips on."""
    known, listing = set(names), {}
    for key, demos in _masks(f).items():
        for demo in set(demos) - known:
            listing.setdefault(demo, []).append(f"mask/{key}")
    if listing:
        missing = sorted(listing, key=lambda d: (len(d), d))
        where = ", ".join(sorted(listing[missing[0]]))
        raise dataset_error(
            path,
            f"filter keys list {len(missing)} demo(s) the file does not have: {missing[0]} (in {where})"
            + (f", and {', '.join(missing[1:4])}" if len(missing) > 1 else ""),
            "remove them from the masks (or restore the demos): robomimic fails on such a key",
        )
    _warn_overlapping_splits(path, _masks(f))


def _warn_overlapping_splits(path: Path, masks: Mapping[str, Sequence[str]]) -> None:
    """A train split and its valid split that share demos validate on training data: named, not refused
    (robomimic itself asserts on it only when training)."""
    for name in sorted(masks):
        prefix = name.removesuffix("train")
        if name.endswith("train") and prefix + "valid" in masks and (prefix == "" or prefix.endswith("_")):
            shared = sorted(set(masks[name]) & set(masks[prefix + "valid"]), key=lambda d: (len(d), d))
            if shared:
                log.warning(
                    "%s: mask/%s and mask/%svalid share %d demo(s) (%s): the validation split is not held "
                    "out; rewrite the split (robomimic's split_train_val.py) so they share none",
                    path, name, prefix, len(shared), ", ".join(shared[:3]),
                )  # fmt: skip


def _low_dim_obs(demo: h5py.Group, path: Path, name: str) -> list[str]:
    """`obs/<key>` of every observation with at most 2 dimensions (not an image), sorted by key."""
    if OBS not in demo:
        raise dataset_error(
            path,
            f"no obs group (this demo has: {', '.join(_contents(demo)) or 'nothing'})",
            "select the state datasets by name with dataset.state=[...], e.g. dataset.state=states",
            name,
        )
    keys = [f"{OBS}/{k}" for k in sorted(demo[OBS]) if demo[OBS][k].ndim <= 2]
    if not keys:
        raise dataset_error(
            path, "no low-dimensional observation keys", "select the state datasets with dataset.state", name
        )
    return keys


def _contents(demo: h5py.Group, shown: int = 12) -> list[str]:
    """The datasets of a demo by path, the top-level ones first (states, actions, obs/<key>, ...)."""
    found: list[str] = []
    demo.visititems(lambda key, node: found.append(key) if isinstance(node, h5py.Dataset) else None)
    found.sort(key=lambda key: (key.count("/"), key))
    return found[:shown] + ([f"... {len(found) - shown} more"] if len(found) > shown else [])


def _read(demo: h5py.Group, key: str) -> np.ndarray | None:
    """Dataset `key` of a demo as float64 (HDF5 converts while reading), or None if there is none.

    h5py's low-level calls: at 10^4 demos of five datasets each, the high-level
    API's per-call overhead would double the time it takes to read the file.
    """
    try:
        node = h5py.h5d.open(demo.id, key.encode())
    except KeyError:
        return None
    out = np.empty(node.shape, dtype=np.float64)
    if out.size:
        node.read(h5py.h5s.ALL, h5py.h5s.ALL, out)
    return out


def _concatenated(demo: h5py.Group, keys: Sequence[str], path: Path, name: str) -> np.ndarray:
    """The datasets `keys` of one demo side by side, as (T, d) float64."""
    parts = []
    for key in keys:
        try:
            values = _read(demo, key)
        except (TypeError, ValueError, OSError) as err:  # strings, compounds: nothing to convert to float
            raise dataset_error(
                path, f"dataset {key!r} is not numeric ({err})", "select numeric datasets", name
            ) from None
        if values is None:
            available = _contents(demo)
            raise dataset_error(
                path,
                f"no dataset {key!r} (this demo has: {', '.join(available)})",
                "select datasets that exist with dataset.state=[...] and dataset.action=...",
                name,
            )
        parts.append(as_columns(values))
    lengths = {len(p) for p in parts}
    if len(lengths) > 1:
        sizes = ", ".join(f"{k}: {len(p)}" for k, p in zip(keys, parts, strict=True))
        raise dataset_error(
            path, f"datasets of different lengths ({sizes})", "every dataset needs one row per step", name
        )
    return np.concatenate(parts, axis=1)


def _control_freq(path: Path, env_args: Any) -> float | None:
    """Frames per second from env_args (robosuite's env_kwargs.control_freq): None if not recorded."""
    try:
        freq = json.loads(env_args)["env_kwargs"]["control_freq"]
    except (TypeError, ValueError, KeyError):
        return None
    try:
        rate = float(freq)
    except (TypeError, ValueError):
        rate = float("nan")
    if not np.isfinite(rate) or rate <= 0:
        raise dataset_error(
            path,
            f"data attribute env_args gives control_freq {freq!r}, not a positive number of steps per second",
            "fix env_args' env_kwargs.control_freq, or give the rate with dataset.fps=<frames per second>",
        )
    return rate


def filter_keys(path: Path) -> dict[str, list[str]]:
    """Every mask/<filter_key> of the file, as lists of demo names."""
    with _open(path) as f:
        return _masks(f)


def _masks(f: h5py.File) -> dict[str, list[str]]:
    if "mask" not in f:
        return {}
    return {
        k: [_text(v) for v in f["mask"][k][()]] for k in f["mask"] if isinstance(f["mask"][k], h5py.Dataset)
    }


def _text(value: bytes | str) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


# ---------------------------------------------------------------- writing


def write_robomimic(
    path: Path,
    episodes: Episodes,
    *,
    obs_keys: Mapping[str, slice],
    env_args: Mapping[str, Any],
    masks: Mapping[str, Sequence[str]] | None = None,
) -> None:
    """Write `episodes` as a robomimic file at `path` (atomically), demos named demo_0..demo_{n-1}.

    `obs_keys` splits each state into named observation keys (obs/<key>, and
    next_obs/<key> one step ahead with the last step repeated); the full state
    is also stored as `states`. Rewards are 0 (the testbed records none) and
    `dones` is 1 on the last step. Values are float64, as read back exactly.
    `masks` maps filter-key names to the demo names they list.
    """
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        data = f.create_group("data")
        for i, (states, actions) in enumerate(zip(episodes.states, episodes.actions, strict=True)):
            demo = data.create_group(f"demo_{i}")
            demo.attrs["num_samples"] = len(actions)
            demo.create_dataset("actions", data=np.asarray(actions, np.float64))
            demo.create_dataset("states", data=np.asarray(states, np.float64))
            demo.create_dataset("rewards", data=np.zeros(len(actions)))
            demo.create_dataset("dones", data=(np.arange(len(actions)) == len(actions) - 1).astype(np.int64))
            following = np.concatenate([states[1:], states[-1:]])
            for key, columns in obs_keys.items():
                demo.create_dataset(f"{OBS}/{key}", data=np.asarray(states[:, columns], np.float64))
                demo.create_dataset(f"next_obs/{key}", data=np.asarray(following[:, columns], np.float64))
        data.attrs["total"] = int(sum(len(a) for a in episodes.actions))
        data.attrs["env_args"] = json.dumps(dict(env_args))
        for name, demos in (masks or {}).items():
            f.create_dataset(f"mask/{name}", data=np.array(list(demos), dtype="S"))


def write_masks(path: Path, masks: Mapping[str, Sequence[str]]) -> None:
    """Write each mask/<name> listing its demos into the file at `path`, replacing a key of that name.

    Demos must exist in the file. Each key is staged under a hidden name and moved into place.
    """
    with _open(path) as f:
        known = set(demo_names(f, path))
    for name, demos in masks.items():
        unknown = sorted(set(demos) - known)
        if unknown:
            raise dataset_error(
                path, f"no demo {unknown[0]!r} for filter key {name!r}", "list existing demos"
            )
    with h5py.File(path, "a") as f:
        for name, demos in masks.items():
            staged = f"mask/.{name}.new"
            if staged in f:
                del f[staged]
            f.create_dataset(staged, data=np.array(list(demos), dtype="S"))
            if f"mask/{name}" in f:
                del f[f"mask/{name}"]
            f.move(staged, f"mask/{name}")
