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
import logging
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from study.atomic import atomic_path
from study.config import RerunConfig
from study.demos import Dataset, DefectLabel
from study.rollouts import Rollouts
from study.sim import SimConfig

log = logging.getLogger(__name__)

APP_PREFIX = "demo-audit"
ACTION_NAMES = ["d_x", "d_y", "d_z", "d_roll", "d_pitch", "d_yaw", "gripper_target"]
ACTION_COLORS = [
    [230, 80, 80],
    [80, 200, 80],
    [80, 120, 240],
    [240, 170, 60],
    [170, 90, 220],
    [60, 200, 200],
    [40, 40, 40],
]

# Curation colours: trained (kept and sampled), kept but not sampled, dropped.
TRAINED = np.array([30, 190, 80, 255], dtype=np.uint8)
KEPT = np.array([150, 215, 165, 200], dtype=np.uint8)
DROPPED = np.array([200, 95, 95, 150], dtype=np.uint8)
DEFECT = np.array([255, 150, 0, 255], dtype=np.uint8)
SUCCESS = np.array([40, 200, 90, 255], dtype=np.uint8)
FAILURE = np.array([230, 50, 50, 255], dtype=np.uint8)

EE_RADIUS = 0.0009
OBJECT_RADIUS = 0.0006
MARK_RADIUS = 0.0045  # defect onset
DOT_RADIUS = 0.0018  # affected steps after the onset
MAX_DOTS = 25
TABLE_COLUMNS = ["demo_id", "score", "kept", "trained", "label"]
EYE = rrb.EyeControls3D(position=(-0.12, -0.56, 0.30), look_target=(-0.02, 0.0, 0.06), eye_up=(0.0, 0.0, 1.0))


def application_id(job: str) -> str:
    """Application id naming regime, metric and seed, without '/'."""
    return f"{APP_PREFIX}_{job}".replace("/", "_")


def write_recording(
    path: Path,
    *,
    job: str,
    sim: SimConfig,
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

    rec = rr.RecordingStream(application_id(job), recording_id=job, send_properties=True)
    with atomic_path(path) as tmp:
        try:
            rec.save(tmp, default_blueprint=_blueprint(shown, curation, dataset, n_rollouts))
            rec.send_recording_name(job)
            _log_scene(rec, sim)
            _log_demos(rec, dataset, curation, shown)
            _log_curation(rec, job, curation, rollouts)
            _log_training(rec, losses)
            _log_rollouts(rec, rollouts, n_rollouts)
            rec.flush()
        except BaseException:
            with contextlib.suppress(Exception):
                rec.disconnect()
            raise
        rec.disconnect()  # closes the file sink, so the rename sees a complete file
    if caps.mode == "spawn":
        open_viewer(path)


# --- pieces -------------------------------------------------------------------------------------------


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


def _log_scene(rec: rr.RecordingStream, sim: SimConfig) -> None:
    low, high = np.asarray(sim.workspace_low, np.float32), np.asarray(sim.workspace_high, np.float32)
    center, half = (low + high) / 2, (high - low) / 2
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        "scene/table",
        rr.Boxes3D(
            centers=[[center[0], center[1], low[2] - 0.002]],
            half_sizes=[[half[0], half[1], 0.002]],
            colors=[[205, 190, 165, 255]],
            fill_mode="solid",
        ),
        static=True,
    )
    rec.log(
        "scene/workspace",
        rr.Boxes3D(centers=[center], half_sizes=[half], colors=[[120, 120, 120, 90]], radii=0.0005),
        static=True,
    )
    rec.log(
        "scene/goal",
        rr.Cylinders3D(
            lengths=[0.002],
            radii=[sim.goal_radius],
            centers=[[sim.goal[0], sim.goal[1], low[2] + 0.001]],
            colors=[[60, 130, 230, 255]],
            fill_mode="solid",
            labels=["goal"],
        ),
        static=True,
    )


def _defect_steps(label: DefectLabel, length: int) -> np.ndarray:
    """Steps of the demo that the defect touched; a truncated demo is marked at its cut."""
    steps = np.arange(max(0, label.start), min(label.stop, length))
    return steps if len(steps) else np.array([length - 1])


def _style(archetype: type, **fields: object) -> list:
    """Component batches converted once and reused for every entity that shares the style."""
    return list(archetype.from_fields(**fields).as_component_batches())


def _log_demos(rec: rr.RecordingStream, dataset: Dataset, curation: pd.DataFrame, shown: list[str]) -> None:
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
    action_style = _style(rr.SeriesLines, colors=ACTION_COLORS, names=ACTION_NAMES, widths=1.5)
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
        ee, obj = states[:, 0:3], states[:, 7:10]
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
        if demo.length not in step_cols:
            step_cols[demo.length] = rr.TimeColumn("step", sequence=np.arange(demo.length, dtype=np.int64))
        step_col = step_cols[demo.length]
        rec.log(f"{base}/gripper", grip_style[status], static=True)
        rec.send_columns(
            f"{base}/gripper", indexes=[step_col], columns=rr.Scalars.columns(scalars=states[:, 6])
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
            columns=rr.Scalars.columns(scalars=states[hit, 6]),
        )


def _steps_text(defect: str, start: int, stop: int) -> str:
    return defect if defect == "clean" else f"{defect} [{start}, {stop})"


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
        return f"{float((part['defect'] != 'clean').mean()) if len(part) else 0.0:.1%}"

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


def _log_rollouts(rec: rr.RecordingStream, rollouts: Rollouts, n_full: int) -> None:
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
            f"{base}/ee", rr.LineStrips3D([states[i, :, 0:3]], colors=[color], radii=EE_RADIUS), static=True
        )
        rec.log(
            f"{base}/object",
            rr.LineStrips3D([states[i, :, 7:10]], colors=[color[:3].tolist() + [110]], radii=OBJECT_RADIUS),
            static=True,
        )
        rec.log(f"{base}/gripper", rr.SeriesLines(colors=[color], names=[f"rollout {i}"]), static=True)
        rec.send_columns(
            f"{base}/gripper",
            indexes=[rr.TimeColumn("step", sequence=np.arange(states.shape[1], dtype=np.int64))],
            columns=rr.Scalars.columns(scalars=states[i, :, 6]),
        )


def _highlight(curation: pd.DataFrame, shown: list[str]) -> str | None:
    """The best-ranked defective demo among those logged (the one the metric missed most), else the best."""
    logged = curation[curation["demo_id"].isin(shown)]
    if logged.empty:
        return None
    defective = logged[logged["defect"] != "clean"]
    return str((defective if len(defective) else logged).iloc[0]["demo_id"])


def _is_local(label: DefectLabel, length: int) -> bool:
    """A defect confined to part of the episode (not noise or tremor over all of it)."""
    return not label.is_clean and not (label.start <= 0 and label.stop >= length)


def _blueprint(shown: list[str], curation: pd.DataFrame, dataset: Dataset, n_rollouts: int) -> rrb.Blueprint:
    highlight = _highlight(curation, shown)
    # Marks of defects that span the whole episode (noise, tremor) would cover that plot: only local ones.
    lengths = {d.demo_id: d.length for d in dataset.demos}
    local = [i for i in shown if _is_local(dataset.labels[i], lengths[i])]
    gripper = [f"+ demos/{i}/gripper" for i in shown] + [f"+ demos/{i}/defect/steps" for i in local]
    scene = rrb.Spatial3DView(
        name="dataset (green = trained, pale = kept, red = dropped, orange = defect)",
        origin="/",
        contents=["+ scene/**", "+ demos/**"],
        eye_controls=EYE,
    )
    evaluation = rrb.Spatial3DView(
        name="rollouts (green = success, red = failure)",
        origin="/",
        contents=["+ scene/**", "+ rollouts/**"],
        eye_controls=EYE,
    )
    series = [
        rrb.TimeSeriesView(
            name="gripper closure, all demos",
            contents=gripper or ["- /**"],
            plot_legend=rrb.PlotLegend(visible=False),
        ),
        rrb.TimeSeriesView(
            name="training loss (timeline train_step)", origin="train", contents=["+ $origin/**"]
        ),
    ]
    if highlight is not None:
        label = dataset.labels[highlight]
        # The deltas are ~0.02 and the gripper target 0..1: hide the target here so the deltas are readable.
        deltas = rr.SeriesLines.from_fields(visible_series=[True] * 6 + [False])
        series.insert(
            0,
            rrb.TimeSeriesView(
                name=f"actions of {highlight} ({label.defect}, steps {label.start}-{label.stop})",
                contents=[f"+ demos/{highlight}/action"],
                overrides={f"/demos/{highlight}/action": deltas},
                plot_legend=rrb.PlotLegend(corner="RightBottom"),
            ),
        )
    if n_rollouts:
        series.append(
            rrb.TimeSeriesView(name="rollout gripper", origin="rollouts", contents=["+ $origin/**"])
        )
    tables = rrb.Tabs(
        rrb.TextDocumentView(name="score table", origin="curation/table"),
        rrb.DataframeView(
            name="scores by rank",
            origin="curation/scores",
            contents=["+ $origin"],
            query=rrb.archetypes.DataframeQuery(
                timeline="rank",
                select=["rank", *(f"/curation/scores:{c}" for c in TABLE_COLUMNS)],
            ),
        ),
        rrb.TextDocumentView(name="summary", origin="curation/summary"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Tabs(scene, evaluation),
            rrb.Vertical(rrb.Tabs(*series), tables, row_shares=[1, 1]),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed", timeline="step", play_state="paused"),
        collapse_panels=True,
    )


def _has_display() -> bool:
    if sys.platform != "linux":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_viewer(path: Path) -> None:
    """Open a Rerun viewer on the finished file; warn instead of failing when that is impossible."""
    if not _has_display():
        warnings.warn(
            f"rerun=spawn: no display, not opening a viewer; the recording is at {path}", stacklevel=2
        )
        return
    cli = Path(sys.executable).parent / "rerun"
    cmd = [str(cli)] if cli.exists() else [sys.executable, "-m", "rerun"]
    try:
        subprocess.Popen(
            [*cmd, str(path)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    except OSError as error:
        warnings.warn(
            f"rerun=spawn: could not start a viewer ({error}); the recording is at {path}", stacklevel=2
        )
