"""The default viewer layout of a job's recording: the 3-D scene, time series and the score table."""

from __future__ import annotations

import pandas as pd
import rerun as rr
import rerun.blueprint as rrb

from study.data.demos import CLEAN, Dataset, DefectLabel
from study.recording.style import AUDIT_TABLE_COLUMNS, TABLE_COLUMNS
from study.testbed import Layout


def _highlight(curation: pd.DataFrame, shown: list[str]) -> str | None:
    """The best-ranked defective demo among those logged (the one the metric missed most), else the best."""
    logged = curation[curation["demo_id"].isin(shown)]
    if logged.empty:
        return None
    defective = logged[logged["defect"] != CLEAN]
    return str((defective if len(defective) else logged).iloc[0]["demo_id"])


def _is_local(label: DefectLabel, length: int) -> bool:
    """A defect confined to part of the episode (not noise or tremor over all of it)."""
    return not label.is_clean and not (label.start <= 0 and label.stop >= length)


def blueprint(
    shown: list[str],
    curation: pd.DataFrame,
    dataset: Dataset,
    n_rollouts: int,
    columns: Layout,
    eye: rrb.EyeControls3D,
) -> rrb.Blueprint:
    highlight = _highlight(curation, shown)
    # Marks of defects that span the whole episode (noise, tremor) would cover that plot: only local ones.
    lengths = {d.demo_id: d.length for d in dataset.demos}
    local = [i for i in shown if _is_local(dataset.labels[i], lengths[i])]
    gripper = [f"+ demos/{i}/gripper" for i in shown] + [f"+ demos/{i}/defect/steps" for i in local]
    scene = rrb.Spatial3DView(
        name="dataset (green = trained, pale = kept, red = dropped, orange = defect)",
        origin="/",
        contents=["+ scene/**", "+ demos/**"],
        eye_controls=eye,
    )
    evaluation = rrb.Spatial3DView(
        name="rollouts (green = success, red = failure)",
        origin="/",
        contents=["+ scene/**", "+ rollouts/**"],
        eye_controls=eye,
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
        # The deltas are small beside the gripper command: hide the command so the deltas are readable.
        visible = [i != columns.gripper_target for i in range(columns.action_dim)]
        deltas = rr.SeriesLines.from_fields(visible_series=visible)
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
    return layout([scene, evaluation], series, score_tables(TABLE_COLUMNS))


def score_tables(columns: list[str]) -> rrb.Tabs:
    """The per-demo score table (markdown), the same rows by rank (dataframe, `columns`), the summary."""
    return rrb.Tabs(
        rrb.TextDocumentView(name="score table", origin="curation/table"),
        rrb.DataframeView(
            name="scores by rank",
            origin="curation/scores",
            contents=["+ $origin"],
            query=rrb.archetypes.DataframeQuery(
                timeline="rank",
                select=["rank", *(f"/curation/scores:{c}" for c in columns)],
            ),
        ),
        rrb.TextDocumentView(name="summary", origin="curation/summary"),
    )


def layout(scenes: list[rrb.View], series: list[rrb.View], tables: rrb.Tabs) -> rrb.Blueprint:
    """3-D tabs on the left; time series over the tables on the right; the time panel collapsed."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Tabs(*scenes),
            rrb.Vertical(rrb.Tabs(*series), tables, row_shares=[1, 1]),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed", timeline="step", play_state="paused"),
        collapse_panels=True,
    )


def audit_blueprint(worst: str, best: str) -> rrb.Blueprint:
    """An audit's layout, the study's arrangement: episodes in 3-D, the extremes' actions, the scores."""
    scene = rrb.Spatial3DView(
        name="episodes coloured by score (red = lowest, green = highest)", origin="/", contents=["+ demos/**"]
    )
    series = [
        rrb.TimeSeriesView(
            name=f"actions of {label} {episode}",
            contents=[f"+ demos/{episode}/action"],
            plot_legend=rrb.PlotLegend(corner="RightBottom"),
        )
        for label, episode in (("lowest-scoring", worst), ("highest-scoring", best))
    ]
    return layout([scene], series, score_tables(AUDIT_TABLE_COLUMNS))
