"""JIGSAWS (Gao et al. 2014; Ahmidi et al. TBME 2017): da Vinci kinematics of eight surgeons, as episodes.

Two layouts of one release are read, found by what the root holds:

    official   <Task>/kinematics/AllGestures/<Trial>.txt and <Task>/meta_file_<Task>.txt
    mirror     raw/<task>/<Trial>.txt, else processed/<task>/<Trial>.csv (the same numbers, a header of
               names), and raw/trial_results/meta_file_<Task>.txt or
               processed/trial_results/meta_file_<Task>.csv
               (GitHub CodeRahman/JIGSAWS-DATA; <task> is the task name in lower case)

A kinematics file has one row per frame at 30 Hz and 76 columns (`KINEMATICS`): the two master
manipulators (MTM, the surgeon's hands) then the two patient-side manipulators (PSM, the robot's
instruments), left before right, each tip position 3, rotation matrix 9, linear velocity 3, angular
velocity 3, gripper angle 1. A meta file row is: trial name, self-reported skill (E, I or N), the
Global Rating Score (GRS, 6-30) and its six sub-scores (1-5 each). The trial name's letter is its
surgeon (Suturing_B001: surgeon B, trial 1); skill is constant per surgeon.

State: the instruments' tip, rotation and gripper (PSM right then left, so that columns 0-2, which
smoothness reads by default, are the right instrument's tip); action: the same of the masters, the
surgeon's commands. Velocities are left out: they are derivatives of the poses already there.
JIGSAWS is licensed for academic research only: nothing here, nor any test, ships its data.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from study.data.formats.episodes import Episodes, check_episode, dataset_error

TASKS = ("Suturing", "Knot_Tying", "Needle_Passing")
SKILLS = {"E": "expert", "I": "intermediate", "N": "novice"}
FPS = 30.0
MANIPULATORS = ("mtm_left", "mtm_right", "psm_left", "psm_right")  # the official column order, 19 each
XYZ, MATRIX = ("x", "y", "z"), tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
PARTS = {"pos": XYZ, "rot": MATRIX, "lin_vel": XYZ, "rot_vel": XYZ, "gripper": ("",)}
_LAYOUT = [(m, part, axis) for m in MANIPULATORS for part, axes in PARTS.items() for axis in axes]
KINEMATICS = tuple(f"{m}_{part}" + (f"_{axis}" if axis else "") for m, part, axis in _LAYOUT)
N_COLUMNS = len(KINEMATICS)  # 76
KEPT = ("pos", "rot", "gripper")  # per manipulator: what a pose command holds
STATE_FEATURES = ("psm_right_ee", "psm_left_ee")  # the instruments (ee: their tips are the end effectors)
ACTION_FEATURES = ("mtm_right", "mtm_left")
MISSING_MODES = ("error", "skip")
GRS_RANGE, SUB_RANGE = (6, 30), (1, 5)


@dataclass(frozen=True)
class Trial:
    """One labelled trial of a meta file."""

    name: str
    skill: str  # E | I | N
    grs: float
    subscores: tuple[float, ...]

    @property
    def surgeon(self) -> str:
        return surgeon(self.name)


def trial_pattern(task: str) -> re.Pattern[str]:
    return re.compile(rf"^{task}_([A-Z])(\d{{3}})$")


def surgeon(trial: str) -> str:
    """The surgeon of a trial: the letter before its three-digit number (Suturing_B001 -> B)."""
    found = re.search(r"_([A-Z])\d{3}$", trial)
    if found is None:
        raise ValueError(f"{trial!r} is not a JIGSAWS trial name (<Task>_<surgeon letter><3 digits>)")
    return found.group(1)


def _columns(manipulator: str) -> list[int]:
    return [k for k, (m, part, _) in enumerate(_LAYOUT) if m == manipulator and part in KEPT]


def _names(manipulator: str, feature: str) -> list[str]:
    return [feature + KINEMATICS[i][len(manipulator) :] for i in _columns(manipulator)]


STATE_COLUMNS = _columns("psm_right") + _columns("psm_left")
ACTION_COLUMNS = _columns("mtm_right") + _columns("mtm_left")
STATE_NAMES = tuple(_names("psm_right", "psm_right_ee") + _names("psm_left", "psm_left_ee"))
ACTION_NAMES = tuple(_names("mtm_right", "mtm_right") + _names("mtm_left", "mtm_left"))


# ---------------------------------------------------------------- where the files are


@dataclass(frozen=True)
class TrialFiles:
    """Where one task's files lie under a root: the kinematics folders in the order tried, the meta file."""

    name: str  # official | mirror
    kinematics: tuple[Path, ...]
    meta: Path


def layout(root: Path, task: str) -> TrialFiles:
    """The task's files under `root`, in whichever layout it has; a wrong task or root is an error."""
    if not root.is_dir():
        raise dataset_error(
            root, "no such folder", "point dataset.path at the JIGSAWS root (the folder of the tasks)"
        )
    if task not in TASKS:
        raise dataset_error(
            root,
            f"dataset.jigsaws_task={task!r} is not a JIGSAWS task",
            f"choose one of {' | '.join(TASKS)} (the names are case-sensitive)",
        )
    if (root / "raw").is_dir() or (root / "processed").is_dir():
        lower = task.lower()
        meta = root / "raw" / "trial_results" / f"meta_file_{task}.txt"
        if not meta.is_file():
            meta = root / "processed" / "trial_results" / f"meta_file_{task}.csv"
        return TrialFiles("mirror", (root / "raw" / lower, root / "processed" / lower), meta)
    if not (root / task).is_dir():
        found = [t for t in TASKS if (root / t).is_dir()]
        raise dataset_error(
            root,
            f"no folder {task}/ (tasks here: {', '.join(found) or 'none'})",
            "point dataset.path at the JIGSAWS root, which holds <Task>/kinematics/AllGestures/ and "
            "<Task>/meta_file_<Task>.txt (or the mirror's raw/ and processed/)",
        )
    return TrialFiles(
        "official", (root / task / "kinematics" / "AllGestures",), root / task / f"meta_file_{task}.txt"
    )


def kinematics_files(where: TrialFiles, task: str) -> dict[str, Path]:
    """Trial name -> its kinematics file: the first folder's, else a later one's (the mirror's CSV) where the
    first lacks it or holds an empty file. Files not named <Task>_<letter><3 digits> are not trials."""
    pattern, found = trial_pattern(task), {}
    for folder in reversed(where.kinematics):  # earlier folders win
        if not folder.is_dir():
            continue
        for path in sorted(folder.iterdir()):
            if path.suffix in (".txt", ".csv") and pattern.match(path.stem):
                if path.stem not in found or path.stat().st_size > 0:
                    found[path.stem] = path
    return found


# ---------------------------------------------------------------- meta file


def read_meta(path: Path, task: str) -> dict[str, Trial]:
    """The meta file's trials by name; a row that is not name, E|I|N, GRS and six sub-scores is an error."""
    if not path.is_file():
        raise dataset_error(
            path,
            "missing meta file",
            f"restore meta_file_{task} from the JIGSAWS release: it holds each trial's skill and GRS",
        )
    pattern, trials = trial_pattern(task), {}
    for line, text in enumerate(path.read_text(errors="replace").splitlines(), start=1):
        fields = [f for f in re.split(r"[\s,]+", text.strip()) if f]
        if not fields or (path.suffix == ".csv" and line == 1 and not pattern.match(fields[0])):
            continue  # a blank line, or the CSV's header
        trial = _meta_row(path, line, fields, pattern)
        if trial.name in trials:
            raise dataset_error(path, f"line {line}: a second row for {trial.name}", "keep one row per trial")
        trials[trial.name] = trial
    if not trials:
        raise dataset_error(path, "no trial rows", f"restore meta_file_{task} from the JIGSAWS release")
    return trials


def _meta_row(path: Path, line: int, fields: list[str], pattern: re.Pattern[str]) -> Trial:
    where = f"line {line}"
    if not pattern.match(fields[0]):
        raise dataset_error(
            path,
            f"{where}: {fields[0]!r} is not a trial of this task",
            "each row starts with <Task>_<letter><3 digits>",
        )
    if len(fields) != 9:
        raise dataset_error(
            path,
            f"{where} ({fields[0]}): {len(fields)} fields",
            "a row is: trial, skill (E/I/N), GRS, then six sub-scores",
        )
    if fields[1] not in SKILLS:
        raise dataset_error(
            path,
            f"{where} ({fields[0]}): unknown skill level {fields[1]!r}",
            f"use one of the codes {', '.join(f'{k} ({v})' for k, v in SKILLS.items())}",
        )
    try:
        grs, *subs = (float(f) for f in fields[2:])
    except ValueError:
        raise dataset_error(
            path, f"{where} ({fields[0]}): a score is not a number", "write GRS and sub-scores as numbers"
        ) from None
    if not GRS_RANGE[0] <= grs <= GRS_RANGE[1] or any(not SUB_RANGE[0] <= s <= SUB_RANGE[1] for s in subs):
        raise dataset_error(
            path, f"{where} ({fields[0]}): a score out of range", "GRS lies in 6-30 and each sub-score in 1-5"
        )
    if sum(subs) != grs:
        raise dataset_error(
            path,
            f"{where} ({fields[0]}): the sub-scores sum to {sum(subs):g}, not the GRS {grs:g}",
            "fix the row",
        )
    return Trial(fields[0], fields[1], grs, tuple(subs))


# ---------------------------------------------------------------- kinematics


def read_kinematics(path: Path) -> np.ndarray:
    """(T, 76) of one kinematics file (whitespace-separated, or the mirror's CSV with a header of names)."""
    rows = []
    for line, text in enumerate(path.read_text(errors="replace").splitlines(), start=1):
        fields = [f for f in re.split(r"[\s,]+", text.strip()) if f]
        if not fields or (line == 1 and path.suffix == ".csv" and not _numeric(fields[0])):
            continue
        if len(fields) != N_COLUMNS:
            raise dataset_error(
                path,
                f"line {line} has {len(fields)} values, not JIGSAWS's {N_COLUMNS}: a truncated or "
                "foreign file",
                "restore the trial's kinematics file from the JIGSAWS release",
            )
        try:
            rows.append([float(f) for f in fields])
        except ValueError:
            raise dataset_error(
                path, f"line {line} holds a value that is not a number", "restore the file"
            ) from None
    return np.asarray(rows, dtype=np.float64).reshape(-1, N_COLUMNS)


def _numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# ---------------------------------------------------------------- the reader


def read_jigsaws(
    root: Path | str,
    state: str | Sequence[str] | None = None,
    action: str | Sequence[str] | None = None,
    fps: float | None = None,
    task: str | None = None,
    missing: str | None = None,
) -> Episodes:
    """Every trial of `task` with kinematics, ordered by name; the episode id is the trial name.

    `missing` (dataset.jigsaws_missing): `error` (default) for a labelled trial whose kinematics are
    absent or empty, `skip` to leave it out (the skipped trials are printed). Kinematics without a
    meta row are read and listed as unlabelled; an empty file without a meta row is left out, listed.
    """
    root = Path(root)
    if task is None:
        raise dataset_error(root, "dataset.jigsaws_task is not set", f"choose one of {' | '.join(TASKS)}")
    if state is not None or action is not None:
        raise dataset_error(
            root,
            "JIGSAWS has fixed state and action columns (dataset.state / dataset.action do not apply)",
            "leave dataset.state and dataset.action null",
        )
    mode = missing or "error"
    if mode not in MISSING_MODES:
        raise ValueError(f"dataset.jigsaws_missing={missing!r} is not allowed: {' | '.join(MISSING_MODES)}")
    where = layout(root, task)
    files, trials = kinematics_files(where, task), read_meta(where.meta, task)
    data = {name: read_kinematics(path) for name, path in files.items()}
    lacking = sorted(n for n in trials if n not in data or len(data[n]) == 0)
    if lacking and mode == "error":
        first = lacking[0]
        problem = (
            "is empty"
            if first in data
            else f"is missing from {' and '.join(str(k) for k in where.kinematics)}"
        )
        raise dataset_error(
            files.get(first, where.meta),
            f"trial {first} is labelled in {where.meta.name} but its kinematics file {problem}"
            + (f" ({len(lacking)} such trials: {', '.join(lacking)})" if len(lacking) > 1 else ""),
            "restore it from the JIGSAWS release, or leave such trials out with dataset.jigsaws_missing=skip",
        )
    empty = sorted(n for n in data if len(data[n]) == 0 and n not in trials)
    unlabelled = sorted(n for n in data if len(data[n]) and n not in trials)
    for what, names in (
        ("labelled, no kinematics", lacking),
        ("unlabelled, empty", empty),
        ("unlabelled", unlabelled),
    ):
        if names:
            print(
                f"jigsaws {task}: {len(names)} trial(s) {what}"
                f"{', left out' if what != 'unlabelled' else ''}: "
                f"{', '.join(names)}"
            )
    names = sorted(n for n in data if len(data[n]))
    if not names:
        raise dataset_error(
            root, f"no {task} kinematics files with frames", "point dataset.path at the JIGSAWS root"
        )
    states = tuple(data[n][:, STATE_COLUMNS] for n in names)
    actions = tuple(data[n][:, ACTION_COLUMNS] for n in names)
    for name, s, a in zip(names, states, actions, strict=True):
        check_episode(files[name], name, s, a, (" + ".join(STATE_FEATURES), " + ".join(ACTION_FEATURES)))
    return Episodes(
        source=root,
        format="jigsaws",
        ids=tuple(names),
        indices=tuple(range(len(names))),
        states=states,
        actions=actions,
        state_features=STATE_FEATURES,
        action_features=ACTION_FEATURES,
        action_names=ACTION_NAMES,
        fps=FPS if fps is None else fps,
        state_names=STATE_NAMES,
    )


def read_trials(root: Path | str, task: str) -> dict[str, Trial]:
    """The labelled trials of `task` under `root` (its meta file), for the labels of an audit."""
    return read_meta(layout(Path(root), task).meta, task)
