"""Rerun recording of one study job: scene, demos with their defects, curation, training, rollouts.

Entity tree (one `rr.RecordingStream` per job, never the global stream):

    scene/table, scene/workspace, scene/goal      static geometry
    demos/<id>/ee, demos/<id>/object              3-D paths, coloured by the curation decision; the ee path
                                                  also holds AnyValues defect, defect_steps, score, rank, kept
    demos/<id>/defect                             defective demos only: onset + dots on the affected steps
    demos/<id>/defect/steps                       ...and the affected steps on the gripper plot
    demos/<id>/gripper, demos/<id>/action         time series on the `step` timeline
    curation/scores                               one row per demo on the `rank` timeline (the score table)
    curation/table, curation/summary              the same table as markdown, and the job's headline numbers
    train/loss                                    training loss on the `train_step` timeline
    rollouts/<i>                                  AnyValues `success`
    rollouts/<i>/ee, rollouts/<i>/object          evaluation paths, green = success, red = failure
    rollouts/<i>/gripper                          gripper closure on the `step` timeline
    eval/success                                  every rollout's flag on the `rollout` timeline

Whole series go out with `send_columns` (no per-step log calls), and styling that
never changes is logged static. The file is written to a temporary sibling and
moved onto `path` only once it is complete, so a killed job leaves no half file.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from study.atomic import atomic_path
from study.checks import require, require_all
from study.data.demos import CLEAN, Dataset, DefectLabel
from study.evaluate.rollouts import Rollouts
from study.recording.blueprint import blueprint
from study.recording.scene import log_goal, log_scene
from study.recording.style import (
    ACTION_COLORS,
    APP_PREFIX,
    DEFECT,
    DOT_RADIUS,
    DROPPED,
    EE_RADIUS,
    FAILURE,
    KEPT,
    MARK_RADIUS,
    MAX_DOTS,
    OBJECT_RADIUS,
    SUCCESS,
    TRAINED,
    eye_controls,
)
from study.recording.viewer import open_viewer
from study.testbed import Layout, Testbed

log = logging.getLogger(__name__)

MODES = ("off", "save", "spawn")


@dataclass
class RerunConfig:
    """What a job records; `conf/rerun/*.yaml` are its modes."""

    mode: str = "save"  # off | save | spawn
    max_demos: int = 400  # demos whose paths are logged
    max_rollouts: int = 50  # rollouts logged in full (the first k)

    def __post_init__(self) -> None:
        require(self.mode in MODES, "rerun.mode", self.mode, " | ".join(MODES))
        require_all(
            "rerun",
            self,
            {"max_demos": (self.max_demos >= 0, ">= 0"), "max_rollouts": (self.max_rollouts >= 0, ">= 0")},
        )


def application_id(job: str) -> str:
    """Application id naming regime, metric and seed, without '/'."""
    return f"{APP_PREFIX}_{job}".replace("/", "_")


def write_recording(
    path: Path,
    *,
    job: str,
    testbed: Testbed,
    dataset: Dataset,
    table: pd.DataFrame,
    losses: np.ndarray,
    rollouts: Rollouts,
    caps: RerunConfig,
) -> None:
    """Write the job's `.rrd` to `path` atomically; in mode "spawn" also open a viewer on it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    curation = _curation_frame(table, dataset)
    shown = [d.demo_id for d in dataset.demos[: max(0, caps.max_demos)]]
    n_rollouts = min(max(0, caps.max_rollouts), len(rollouts.success))

    layout, scene = testbed.layout, testbed.scene()
    view = blueprint(shown, curation, dataset, n_rollouts, layout, eye_controls(scene))
    with recording_file(path, job, view) as rec:
        log_scene(rec, scene)
        _log_demos(rec, dataset, curation, shown, layout)
        _log_curation(rec, job, curation, rollouts)
        _log_training(rec, losses)
        _log_rollouts(rec, rollouts, n_rollouts, layout)
    if caps.mode == "spawn":
        open_viewer(path)


@contextlib.contextmanager
def recording_file(path: Path, name: str, default_blueprint: rrb.Blueprint) -> Iterator[rr.RecordingStream]:
    """A stream (recording id and name `name`) saved to `path`: to a temporary sibling, renamed once
    the block has logged everything and the file sink is closed; nothing is left if the block fails."""
    rec = rr.RecordingStream(application_id(name), recording_id=name, send_properties=True)
    with atomic_path(Path(path)) as tmp:
        try:
            rec.save(tmp, default_blueprint=default_blueprint)
            rec.send_recording_name(name)
            yield rec
            rec.flush()
        except BaseException:
            with contextlib.suppress(Exception):
                rec.disconnect()
            raise
        rec.disconnect()  # closes the file sink, so the rename sees a complete file
        check_complete(tmp, Path(path))


def check_complete(written: Path, target: Path) -> None:
    """Refuse a recording the file sink could not finish: on a full disk it logs and goes on, and the
    file is cut short, without the footer a finished one ends with. Raised as an OSError naming
    `target`, so the job's failure and the command's one line say where (`study.atomic.write_problem`)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # rerun warns of a file without its footer and reads on
        try:
            RrdReader(written)
        except (RuntimeError, OSError, Warning) as err:
            reason = str(err).split(". ")[0]
            raise OSError(errno.EIO, f"the recording came out incomplete ({reason})", str(target)) from err


def _curation_frame(table: pd.DataFrame, dataset: Dataset) -> pd.DataFrame:
    """The job's table indexed by demo id, with the label range joined in."""
    frame = table.set_index("demo_id", drop=False)
    missing = set(dataset.ids) - set(frame.index)
    if missing:
        raise ValueError(
            f"the curation table lacks {len(missing)} demo ids of the dataset, e.g. {min(missing)!r}"
        )
    labels = [dataset.labels[i] for i in frame.index]
    frame = frame.assign(
        defect=[lab.defect for lab in labels],
        start=[lab.start for lab in labels],
        stop=[lab.stop for lab in labels],
        trained=frame["trained"].astype(bool) if "trained" in frame else False,
        kept=frame["kept"].astype(bool),
    )
    return frame.sort_values("rank")


def _status_color(kept: bool, trained: bool) -> np.ndarray:
    return TRAINED if trained else KEPT if kept else DROPPED


def _defect_steps(label: DefectLabel, length: int) -> np.ndarray:
    """Steps of the demo that the defect touched; a truncated demo is marked at its cut."""
    steps = np.arange(max(0, label.start), min(label.stop, length))
    return steps if len(steps) else np.array([length - 1])


def _style(archetype: type, **fields: object) -> list:
    """Component batches converted once and reused for every entity that shares the style."""
    return list(archetype.from_fields(**fields).as_component_batches())


def _log_demos(
    rec: rr.RecordingStream, dataset: Dataset, curation: pd.DataFrame, shown: list[str], layout: Layout
) -> None:
    demos = {d.demo_id: d for d in dataset.demos}
    statuses = {(k, t): _status_color(k, t) for k in (False, True) for t in (False, True)}
    ee_style = {
        s: _style(rr.LineStrips3D, colors=[c], radii=EE_RADIUS, show_labels=False)
        for s, c in statuses.items()
    }
    obj_style = {
        s: _style(rr.LineStrips3D, colors=[c[:3].tolist() + [90]], radii=OBJECT_RADIUS)
        for s, c in statuses.items()
    }
    grip_style = {s: _style(rr.SeriesLines, colors=[c], widths=1.0) for s, c in statuses.items()}
    names = layout.action_names
    action_style = _style(rr.SeriesLines, colors=ACTION_COLORS[: len(names)], names=names, widths=1.5)
    mark_style = _style(rr.Points3D, colors=[DEFECT], show_labels=False)
    steps_style = _style(rr.SeriesPoints, colors=[DEFECT], marker_sizes=2.0)
    step_cols: dict[int, rr.TimeColumn] = {}
    rows = {
        r["demo_id"]: r for r in curation[["demo_id", "score", "rank", "kept", "trained"]].to_dict("records")
    }
    for index, demo_id in enumerate(shown):
        demo, row, label = demos[demo_id], rows[demo_id], dataset.labels[demo_id]
        status = (bool(row["kept"]), bool(row["trained"]))
        states = demo.states.astype(np.float32)
        ee, obj = states[:, layout.ee_position], states[:, layout.object_position]
        base = f"demos/{demo_id}"
        what = "trained" if status[1] else "kept" if status[0] else "dropped"
        # The curation facts ride on the ee path itself: selecting the path in the viewer shows them.
        facts = rr.AnyValues(
            demo_index=pa.array([index], pa.int64()),
            defect=pa.array([label.defect]),
            defect_steps=pa.array([[label.start, label.stop]], pa.list_(pa.int64())),
            score=pa.array([float(row["score"])]),
            rank=pa.array([int(row["rank"])], pa.int64()),
            kept=pa.array([status[0]]),
            trained=pa.array([status[1]]),
        )
        text = f"{demo_id} rank {int(row['rank'])} {what} ({label.defect})"
        rec.log(
            f"{base}/ee",
            rr.LineStrips3D.from_fields(strips=[ee], labels=[text]),
            ee_style[status],
            facts,
            static=True,
        )
        rec.log(f"{base}/object", rr.LineStrips3D.from_fields(strips=[obj]), obj_style[status], static=True)
        log_goal(rec, base, states, layout)
        if demo.length not in step_cols:
            step_cols[demo.length] = rr.TimeColumn("step", sequence=np.arange(demo.length, dtype=np.int64))
        step_col = step_cols[demo.length]
        rec.log(f"{base}/gripper", grip_style[status], static=True)
        rec.send_columns(
            f"{base}/gripper",
            indexes=[step_col],
            columns=rr.Scalars.columns(scalars=states[:, layout.gripper]),
        )
        rec.log(f"{base}/action", action_style, static=True)
        rec.send_columns(
            f"{base}/action",
            indexes=[step_col],
            columns=rr.Scalars.columns(scalars=demo.actions.astype(np.float32)),
        )
        if label.is_clean:
            continue
        hit = _defect_steps(label, demo.length)
        # Onset (large) and then dots along the affected steps, over the path without hiding its colour.
        dots = hit[:: max(1, -(-len(hit) // MAX_DOTS))]
        text = f"{label.defect} @ step {int(hit[0])}" + (f"..{int(hit[-1])}" if len(hit) > 1 else "")
        mark = rr.Points3D.from_fields(
            positions=ee[dots],
            radii=np.r_[MARK_RADIUS, np.full(len(dots) - 1, DOT_RADIUS)].astype(np.float32),
            labels=[text] * len(dots),
        )
        rec.log(f"{base}/defect", mark, mark_style, static=True)
        rec.log(f"{base}/defect/steps", steps_style, static=True)
        rec.send_columns(
            f"{base}/defect/steps",
            indexes=[rr.TimeColumn("step", sequence=hit)],
            columns=rr.Scalars.columns(scalars=states[hit, layout.gripper]),
        )


def _steps_text(defect: str, start: int, stop: int) -> str:
    return defect if defect == CLEAN else f"{defect} [{start}, {stop})"


def _markdown_table(curation: pd.DataFrame) -> str:
    lines = [
        "| rank | demo | score | kept | trained | defect (hidden label), steps |",
        "|---:|---|---:|:---:|:---:|---|",
    ]
    for r in curation.itertuples(index=False):
        steps = _steps_text(r.defect, r.start, r.stop)
        lines.append(
            f"| {r.rank} | {r.demo_id} | {r.score:.4g} | {'yes' if r.kept else 'no'} | "
            f"{'yes' if r.trained else ''} | {steps} |"
        )
    return "\n".join(lines)


def _log_curation(rec: rr.RecordingStream, job: str, curation: pd.DataFrame, rollouts: Rollouts) -> None:
    rank = rr.TimeColumn("rank", sequence=curation["rank"].to_numpy(np.int64))
    rec.send_columns(
        "curation/scores",
        indexes=[rank],
        columns=rr.AnyValues.columns(
            demo_id=curation["demo_id"].astype(str).tolist(),
            score=curation["score"].to_numpy(np.float64),
            kept=curation["kept"].to_numpy(bool),
            trained=curation["trained"].to_numpy(bool),
            defect=curation["defect"].astype(str).tolist(),
            defect_start=curation["start"].to_numpy(np.int64),
            defect_stop=curation["stop"].to_numpy(np.int64),
            label=[
                _steps_text(d, a, b)
                for d, a, b in zip(curation["defect"], curation["start"], curation["stop"], strict=True)
            ],
        ),
    )
    rec.log(
        "curation/table", rr.TextDocument(_markdown_table(curation), media_type="text/markdown"), static=True
    )
    kept, trained = curation[curation["kept"]], curation[curation["trained"]]

    def share(part: pd.DataFrame) -> str:
        return f"{float((part['defect'] != CLEAN).mean()) if len(part) else 0.0:.1%}"

    success = np.asarray(rollouts.success, dtype=bool)
    summary = "\n".join(
        [
            f"# {job}",
            "",
            f"- pool: {len(curation)} demos, {share(curation)} defective",
            f"- kept: {len(kept)} demos, {share(kept)} defective",
            f"- trained on: {len(trained)} demos, {share(trained)} defective",
            f"- rollout success: {float(success.mean()) if len(success) else 0.0:.1%} of {len(success)}",
            "",
            "Colours: dark green = trained on, pale green = kept, red = dropped; orange = injected defect.",
        ]
    )
    rec.log("curation/summary", rr.TextDocument(summary, media_type="text/markdown"), static=True)


def _log_training(rec: rr.RecordingStream, losses: np.ndarray) -> None:
    losses = np.asarray(losses, dtype=np.float64).reshape(-1)
    rec.log("train/loss", rr.SeriesLines(colors=[[30, 110, 220]], names=["loss"], widths=1.5), static=True)
    if len(losses):
        rec.send_columns(
            "train/loss",
            indexes=[rr.TimeColumn("train_step", sequence=np.arange(len(losses), dtype=np.int64))],
            columns=rr.Scalars.columns(scalars=losses),
        )


def _log_rollouts(rec: rr.RecordingStream, rollouts: Rollouts, n_full: int, layout: Layout) -> None:
    success = np.asarray(rollouts.success, dtype=bool).reshape(-1)
    if len(success):
        rec.send_columns(
            "eval/success",
            indexes=[rr.TimeColumn("rollout", sequence=np.arange(len(success), dtype=np.int64))],
            columns=rr.AnyValues.columns(success=success),
        )
    states = np.asarray(rollouts.states, dtype=np.float32)
    for i in range(n_full):
        ok = bool(success[i])
        color = SUCCESS if ok else FAILURE
        base = f"rollouts/{i}"
        rec.log(base, rr.AnyValues(success=ok, rollout_index=i), static=True)
        rec.log(
            f"{base}/ee",
            rr.LineStrips3D([states[i, :, layout.ee_position]], colors=[color], radii=EE_RADIUS),
            static=True,
        )
        rec.log(
            f"{base}/object",
            rr.LineStrips3D(
                [states[i, :, layout.object_position]],
                colors=[color[:3].tolist() + [110]],
                radii=OBJECT_RADIUS,
            ),
            static=True,
        )
        rec.log(f"{base}/gripper", rr.SeriesLines(colors=[color], names=[f"rollout {i}"]), static=True)
        rec.send_columns(
            f"{base}/gripper",
            indexes=[rr.TimeColumn("step", sequence=np.arange(states.shape[1], dtype=np.int64))],
            columns=rr.Scalars.columns(scalars=states[i, :, layout.gripper]),
        )
