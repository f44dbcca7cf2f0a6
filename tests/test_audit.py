"""The audit of users' datasets: the study's scores, outputs users' tools take, clear rejections.

End-to-end runs call the real CLIs (`python -m study.export`, `python -m
study.audit`) in a subprocess, from a working directory outside the project,
writing into tmp_path.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from study.audit.app import audit_metric
from study.audit.app import main as audit_main
from study.audit.config import DatasetConfig, ExportConfig, LabelsConfig, dataset_folder
from study.audit.job import AuditSpec, load_dataset, run_audit
from study.audit.labels import read_labels
from study.bench.audit import bench as bench_audit
from study.data.defects import make_dataset
from study.data.formats import DatasetError, Episodes, filter_keys
from study.metrics import PAPER_DETECTORS, metric_named
from study.metrics.detection import auroc
from study.pipeline.config import PROJECT_ROOT
from study.pipeline.job import score_pool
from study.pipeline.layout import (
    AUDIT_RESULT,
    CURATED,
    DROP_LIST,
    KEEP_LIST,
    RECORDING,
    SCORES,
    audit_dir,
    export_dir,
    pool_name,
)
from study.pipeline.run import build_spec
from study.recording import RerunConfig
from study.recording.audit import shown_episodes, write_audit_recording
from study.recording.style import SCORE_HIGH, SCORE_LOW
from tests.conftest import ENV, cli, run_main
from tests.test_formats import _robomimic_like, corrupted
from tests.test_formats import small as small  # noqa: F401  (the fixture, for the bad-input runs)
from tests.test_recording import column, read

SEED, POOL = 5, pool_name("subtle", 5, 40)  # the smoke scale's 40-demo pool


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """`python -m study.export scale=smoke seed=5`, run from outside the project."""
    outputs = tmp_path_factory.mktemp("outputs")
    done = cli("study.export", "scale=smoke", f"seed={SEED}", f"paths.outputs={outputs}", cwd=outputs)
    assert done.returncode == 0, done.stderr[-3000:]
    root = export_dir(outputs, POOL)
    return {
        "outputs": outputs,
        "lerobot": root / f"{POOL}_lerobot",
        "robomimic": root / f"{POOL}_robomimic.hdf5",
        "labels": root / "labels.csv",
    }


@pytest.fixture(scope="module")
def study_scores(compose) -> dict[str, pd.Series]:
    """The study's own scores of the same pool: scores.csv of `study.run ... metric=<m>`, by demo id."""
    out = {}
    for name in PAPER_DETECTORS:
        cfg = compose("regime=subtle", "scale=smoke", f"seed={SEED}", f"metric={name}")
        spec = build_spec(cfg, Path("unused"))
        pool = make_dataset(spec.regime, spec.defects, spec.make_testbed(), spec.scale.pool_size, spec.seed)
        out[name] = pd.Series(score_pool(spec, pool), index=pool.ids)
        out["is_clean"] = pd.Series(pool.labels.is_clean(pool.ids), index=pool.ids)
    return out


def test_export_cli_writes_both_formats_and_the_labels(exported: dict[str, Path]) -> None:
    assert (exported["lerobot"] / "meta" / "info.json").is_file()
    assert exported["robomimic"].is_file()
    labels = pd.read_csv(exported["labels"])
    assert list(labels.columns[:3]) == ["episode_id", "study_id", "label"]
    assert list(labels["episode_id"]) == list(range(40)) and list(labels["study_id"]) == sorted(
        labels["study_id"]
    )
    masks = filter_keys(exported["robomimic"])
    assert set(masks["clean"]) == {f"demo_{i}" for i in labels.loc[labels["label"] == "clean", "episode_id"]}


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["lerobot", "robomimic"])
def test_round_trip_scores_equal_the_study(
    exported: dict[str, Path], study_scores: dict[str, pd.Series], tmp_path: Path, fmt: str
) -> None:
    """Export a pool, audit it with every detector in one sweep: the scores are the study's, bit for bit."""
    done = cli(
        "study.audit",
        "-m",
        f"dataset.format={fmt}",
        f"dataset.path={exported[fmt]}",
        f"metric={','.join(PAPER_DETECTORS)}",
        f"seed={SEED}",
        f"paths.outputs={tmp_path}",
        "dataset.labels.source=csv",
        f"dataset.labels.csv={exported['labels']}",
        "dataset.labels.positive=[clean]",
        f"rerun={'save' if fmt == 'lerobot' else 'off'}",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    study_id = pd.read_csv(exported["labels"]).set_index("episode_id")["study_id"]
    name = dataset_folder(tmp_path, {"path": str(exported[fmt]), "format": fmt})
    for metric in PAPER_DETECTORS:
        folder = audit_dir(tmp_path, name, metric)
        table = pd.read_csv(folder / SCORES)
        index = table["episode_id"].astype(str).str.removeprefix("demo_").astype(int)
        ours = pd.Series(table["score"].to_numpy(), index=study_id.loc[index].to_numpy()).sort_index()
        theirs = study_scores[metric].sort_index()
        assert list(ours.index) == list(theirs.index)
        np.testing.assert_array_equal(ours.to_numpy(), theirs.to_numpy(), err_msg=metric)
        result = json.loads((folder / AUDIT_RESULT).read_text())
        clean = study_scores["is_clean"].sort_index().to_numpy()
        assert result["detection"]["auroc"] == pytest.approx(auroc(theirs.to_numpy(), clean), abs=1e-12)
        assert (folder / RECORDING).exists() == (fmt == "lerobot")
    if fmt == "lerobot":  # the printed command drops exactly the episodes the last audit did not keep
        command = done.stdout.strip().splitlines()[-1]
        folder = audit_dir(tmp_path, name, PAPER_DETECTORS[-1])
        drop = json.loads((folder / DROP_LIST).read_text())
        table = pd.read_csv(folder / SCORES)
        assert sorted(drop) == sorted(table.loc[~table["kept"], "episode_id"])
        assert command.startswith("lerobot-edit-dataset ")
        assert "--operation.type delete_episodes" in command
        assert f'--operation.episode_indices "{json.dumps(drop)}"' in command
        assert f"--root {exported['lerobot']}" in command
    else:  # one curated copy per audited file, beside the metric folders, one mask per metric
        masks = filter_keys(audit_dir(tmp_path, name, "knn").parent / CURATED)
        assert {f"audit_{m}" for m in PAPER_DETECTORS} <= set(masks)
        assert not (audit_dir(tmp_path, name, "knn") / CURATED).exists()


def _spec(fmt: str, path: Path, out_dir: Path, metric: str = "length", **dataset: object) -> AuditSpec:
    return AuditSpec(
        dataset=DatasetConfig(format=fmt, path=str(path), **dataset),
        metric_name=metric,
        metric=metric_named(metric),
        export=ExportConfig(filter_key=f"audit_{metric}"),
        rerun=RerunConfig(mode="off"),
        out_dir=out_dir,
    )


def test_lerobot_outputs_scores_keep_list_and_drop_list(exported: dict[str, Path], tmp_path: Path) -> None:
    spec = _spec("lerobot", exported["lerobot"], tmp_path / "out", keep_fraction=0.75)
    episodes = load_dataset(spec.dataset)
    result = run_audit(spec, episodes)
    table = pd.read_csv(tmp_path / "out" / SCORES)
    assert list(table.columns) == ["episode_id", "score", "rank", "kept"]
    assert list(table["rank"]) == list(range(1, 41)) and table["score"].is_monotonic_decreasing
    lengths = {str(i): len(s) for i, s in zip(episodes.ids, episodes.states, strict=True)}
    np.testing.assert_array_equal(table["score"], [lengths[str(i)] for i in table["episode_id"]])
    assert table["kept"].sum() == 30 and table["kept"].iloc[:30].all()
    keep = (tmp_path / "out" / KEEP_LIST).read_text().split()
    assert keep == sorted(keep, key=int) and set(keep) == set(
        table.loc[table["kept"], "episode_id"].astype(str)
    )
    drop = json.loads((tmp_path / "out" / DROP_LIST).read_text())
    assert sorted(drop + [int(k) for k in keep]) == list(range(40))
    assert result["n_kept"] == 30 and result["n_dropped"] == 10
    assert re.search(r'--operation\.episode_indices "\[[\d, ]+\]"$', result["exports"]["lerobot_command"])


def test_robomimic_filter_key_goes_to_a_copy_unless_asked_in_place(
    exported: dict[str, Path], tmp_path: Path
) -> None:
    source = tmp_path / "pool.hdf5"
    shutil.copyfile(exported["robomimic"], source)
    before = source.read_bytes()
    spec = _spec("robomimic", source, tmp_path / "copy")
    run_audit(spec, load_dataset(spec.dataset))
    kept = (tmp_path / "copy" / KEEP_LIST).read_text().split()
    assert filter_keys(tmp_path / "copy" / CURATED)["audit_length"] == kept
    assert source.read_bytes() == before, "the source stays untouched by default"
    with h5py.File(tmp_path / "copy" / CURATED, "r") as f:
        assert f["mask/audit_length"].dtype.kind == "S"

    spec.export, spec.out_dir = ExportConfig(robomimic="in_place", filter_key="mine"), tmp_path / "in_place"
    result = run_audit(spec, load_dataset(spec.dataset))
    assert filter_keys(source)["mine"] == kept and result["exports"]["filter_key_file"] == str(source)
    assert not (tmp_path / "in_place" / CURATED).exists()

    spec.export, spec.out_dir = ExportConfig(robomimic="off"), tmp_path / "off"
    assert run_audit(spec, load_dataset(spec.dataset))["exports"]["filter_key"] is None
    assert not (tmp_path / "off" / CURATED).exists()


def test_multi_human_labels_from_filter_keys_give_an_auroc(tmp_path: Path) -> None:
    _robomimic_like(
        tmp_path / "can_mh.hdf5"
    )  # lengths: demo_0 6, demo_1 3 (worse), demo_2 4 (okay), demo_10 5
    labels = LabelsConfig(source="filter_keys", positive=["better"])
    spec = _spec("robomimic", tmp_path / "can_mh.hdf5", tmp_path / "out", labels=labels)
    result = run_audit(spec, load_dataset(spec.dataset))
    detect = result["detection"]
    assert detect["auroc"] == 1.0 and detect["auroc_by_label"] == {"okay": 1.0, "worse": 1.0}
    assert detect["counts"] == {"better": 2, "okay": 1, "worse": 1} and detect["n_positive"] == 2
    table = pd.read_csv(tmp_path / "out" / SCORES)
    assert dict(zip(table["episode_id"], table["label"], strict=True))["demo_10"] == "better"
    spec.dataset.labels = LabelsConfig(source="filter_keys", positive=["worse"])  # the sign is not flipped
    assert run_audit(spec, load_dataset(spec.dataset))["detection"]["auroc"] == 0.0


def test_labels_from_a_csv_match_ids_or_indices(tmp_path: Path) -> None:
    _robomimic_like(tmp_path / "can_mh.hdf5")
    (tmp_path / "labels.csv").write_text("episode_id,label\ndemo_0,good\n10,good\n1,bad\n")
    episodes = load_dataset(DatasetConfig(format="robomimic", path=str(tmp_path / "can_mh.hdf5")))
    labels = read_labels(
        LabelsConfig(source="csv", csv=str(tmp_path / "labels.csv"), positive=["good"]), episodes
    )
    assert labels.by_id == {"demo_0": "good", "demo_10": "good", "demo_1": "bad"}


LABEL_ERRORS = {
    "filter keys on LeRobot": ("lerobot", {"source": "filter_keys"}, "needs a robomimic file"),
    "missing filter key": (
        "robomimic",
        {"source": "filter_keys", "keys": ["expert"]},
        "no filter key mask/expert",
    ),
    "overlapping keys": (
        "robomimic",
        {"source": "filter_keys", "keys": ["better", "train"]},
        "listed under both",
    ),
    "unknown csv id": (
        "robomimic",
        {"source": "csv", "csv": "bad.csv"},
        "line 2: the dataset has no episode",
    ),
    "one class": (
        "robomimic",
        {"source": "filter_keys", "positive": ["better", "okay", "worse"]},
        "needs good and bad",
    ),
}


@pytest.mark.parametrize("case", LABEL_ERRORS)
def test_label_problems_are_clear_errors(tmp_path: Path, exported: dict[str, Path], case: str) -> None:
    fmt, labels, message = LABEL_ERRORS[case]
    _robomimic_like(tmp_path / "can_mh.hdf5")
    (tmp_path / "bad.csv").write_text("episode_id,label\ndemo_7,good\n")
    if "csv" in labels:
        labels = {**labels, "csv": str(tmp_path / labels["csv"])}
    path = exported["lerobot"] if fmt == "lerobot" else tmp_path / "can_mh.hdf5"
    episodes = load_dataset(DatasetConfig(format=fmt, path=str(path)))
    with pytest.raises(DatasetError, match=re.escape(message)):
        read_labels(LabelsConfig(**labels), episodes)


def test_recording_colours_episodes_by_score_in_the_study_layout(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    n = 30
    episodes = Episodes(
        source=tmp_path,
        format="lerobot",
        ids=tuple(str(i) for i in range(n)),
        indices=tuple(range(n)),
        states=tuple(rng.normal(size=(20, 4)) for _ in range(n)),
        actions=tuple(rng.normal(size=(20, 2)) for _ in range(n)),
        state_features=("observation.state",),
        action_features=("action",),
        action_names=("a0", "a1"),
        fps=10.0,
    )
    scores = rng.normal(size=n)
    order = np.argsort(-scores)
    table = pd.DataFrame(
        {"episode_id": [str(i) for i in order], "score": scores[order], "rank": np.arange(1, n + 1)}
    )
    table["kept"] = table["rank"] <= 24
    path = tmp_path / RECORDING
    write_audit_recording(
        path,
        name="toy_knn",
        episodes=episodes,
        table=table,
        xyz_columns=[1, 2, 3],
        caps=RerunConfig("save", 10, 0),
        summary="# toy",
    )
    verify = subprocess.run(
        [str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(path)], env=ENV, capture_output=True
    )
    assert verify.returncode == 0, verify.stderr.decode()[-2000:]
    chunks, reader = read(path)
    shown = {p.split("/")[1] for p in chunks if p.startswith("demos/") and p.endswith("/ee")}
    assert shown == set(shown_episodes(table, 10)) and len(shown) == 10
    worst, best = table["episode_id"].iloc[-1], table["episode_id"].iloc[0]
    assert {worst, best} <= shown and set(table["episode_id"].iloc[-5:]) <= shown, (
        "the worst half-budget is drawn"
    )
    for episode, color in ((worst, SCORE_LOW), (best, SCORE_HIGH)):
        [packed] = column(chunks[f"demos/{episode}/ee"], "LineStrips3D:colors")
        assert packed == int.from_bytes(bytes(color.tolist()), "big"), episode
        [strip] = column(chunks[f"demos/{episode}/ee"], "LineStrips3D:strips")
        np.testing.assert_allclose(np.array(strip), episodes.states[int(episode)][:, 1:4], atol=1e-6)
    assert column(chunks["curation/scores"], "episode_id") == list(table["episode_id"])
    kinds = []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            kinds += [v[0] for v in batch.column("ViewBlueprint:class_identifier").to_pylist()]
    assert kinds.count("3D") == 1 and {"TimeSeries", "Dataframe", "TextDocument"} <= set(kinds)


@pytest.fixture(scope="module")
def compose_audit(compose):
    return lambda *overrides: compose(*overrides, config_name="audit", hydra=True)


@pytest.mark.parametrize("metric", PAPER_DETECTORS)
def test_every_detector_composes_into_an_audit_metric(compose_audit, metric: str) -> None:
    cfg = compose_audit(f"metric={metric}", "dataset.path=/data/my_pusht", "dataset.fps=30")
    built = audit_metric(cfg, Path("/data/my_pusht"))
    assert built.name == metric
    if hasattr(built, "rate_hz"):
        assert built.rate_hz == pytest.approx(30.0), "the dataset's frame rate, not the simulator's"
    run_dir = OmegaConf.to_container(cfg.hydra.run, resolve=True)["dir"]
    folder = dataset_folder(PROJECT_ROOT / "outputs", {"path": "/data/my_pusht", "format": "lerobot"})
    assert Path(run_dir) == audit_dir(PROJECT_ROOT / "outputs", folder, metric)


def test_label_reading_and_frame_rate_free_metrics_need_no_fps(compose_audit) -> None:
    with pytest.raises(ValueError, match="not an audit metric"):
        audit_metric(compose_audit("metric=oracle", "dataset.path=x"), Path("x"))
    with pytest.raises(DatasetError, match=r"needs the frame rate.*dataset\.fps="):
        audit_metric(compose_audit("metric=smoothness", "dataset.path=x"), Path("x"))
    assert audit_metric(compose_audit("metric=knn", "dataset.path=x"), Path("x")).name == "knn"


CLI_BAD = [  # one run of the CLI's main per kind of bad input, alternating the formats
    ("lerobot", "missing file"),
    ("lerobot", "missing column"),
    ("robomimic", "unknown feature"),
    ("robomimic", "empty episode"),
    ("lerobot", "nan"),
    ("robomimic", "mismatched lengths"),
    ("lerobot", "unsupported version"),
]


@pytest.mark.slow
@pytest.mark.parametrize(("fmt", "case"), CLI_BAD)
def test_bad_input_fails_clearly_and_writes_nothing(
    tmp_path: Path,
    small: dict[str, Path],
    fmt: str,
    case: str,  # noqa: F811
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """`study.audit`'s main in this process, run from outside the project (the fresh-process
    round trips are the export and audit tests above)."""
    path, overrides, (file, episode, problem, fix) = corrupted(fmt, case, small, tmp_path)
    args = [
        f"dataset.format={fmt}",
        f"dataset.path={path}",
        "metric=knn",
        f"paths.outputs={tmp_path / 'out'}",
    ]
    for key, value in overrides.items():
        args.append(f"dataset.{key}=" + (f"[{','.join(value)}]" if isinstance(value, list) else value))
    monkeypatch.chdir(tmp_path)
    done = run_main(audit_main, *args, capture=capsys)
    assert done.returncode == 1, done.stdout + done.stderr
    for part in (file, episode, problem, fix):
        assert part in done.stderr, f"{part!r} missing from: {done.stderr}"
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists(), "nothing written"


@pytest.mark.slow
def test_a_bad_dataset_fails_a_fresh_audit_process_with_one_message(
    tmp_path: Path, small: dict[str, Path]
) -> None:
    path, overrides, (file, _, problem, _) = corrupted("robomimic", "unknown feature", small, tmp_path)
    args = [
        "dataset.format=robomimic",
        f"dataset.path={path}",
        "metric=knn",
        f"paths.outputs={tmp_path / 'out'}",
    ]
    args += [f"dataset.{key}={value}" for key, value in overrides.items()]
    done = cli("study.audit", *args, cwd=tmp_path)
    assert done.returncode == 1 and file in done.stderr and problem in done.stderr, done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "out").exists()


def test_bench_audits_both_formats_with_every_detector(tmp_path: Path) -> None:
    table, costs = bench_audit(tmp_path, n_episodes=30)
    assert sorted(set(table["format"])) == ["lerobot", "robomimic"]
    assert sorted(table["metric"]) == sorted(PAPER_DETECTORS * 2)
    assert (table["seconds"] > 0).all() and costs["export_seconds"] > 0 and costs["report_seconds"] > 0
    assert (tmp_path / "audit" / "robomimic" / "knn" / SCORES).is_file()


def test_output_folder_names_and_reruns_reproduce(exported: dict[str, Path], tmp_path: Path) -> None:
    from study.audit.config import dataset_name

    (tmp_path / "v3.0_pusht").mkdir()
    assert dataset_name(str(tmp_path / "v3.0_pusht"), None) == "v3.0_pusht", "a folder keeps its dots"
    assert dataset_name("can/mh/low_dim.hdf5", None) == "low_dim" and dataset_name("x", "mine") == "mine"
    tables = []
    for run in ("a", "b"):
        spec = _spec("lerobot", exported["lerobot"], tmp_path / run, metric="iforest")
        spec.metric = metric_named("iforest", seed=SEED)
        run_audit(spec, load_dataset(spec.dataset))
        tables.append((tmp_path / run / SCORES).read_text())
    assert tables[0] == tables[1], "same config and seed: the same scores, byte for byte"


# ------------------------------------------------------------ episode length in an audit


@pytest.mark.parametrize("fmt", ["lerobot", "robomimic"])
def test_an_audit_reports_each_metrics_length_confound_and_truncates_on_request(
    exported: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], fmt: str
) -> None:
    common = (f"dataset.format={fmt}", f"dataset.path={exported[fmt]}", "rerun=off", "export.robomimic=off")
    whole = run_main(audit_main, *common, "metric=all", f"paths.outputs={tmp_path / 'a'}", capture=capsys)
    assert whole.returncode == 0, whole.stderr
    result = json.loads(next((tmp_path / "a").rglob(AUDIT_RESULT)).read_text())
    length = result["per_metric"]["length"]
    assert length["length_spearman"] == pytest.approx(1.0) and length["length_confound"] == "severe"
    assert "length: Spearman r 1.00 with episode length (severe)" in whole.stdout + whole.stderr
    severities = {m["length_confound"] for m in result["per_metric"].values()}
    assert severities <= {"none", "mild", "moderate", "severe"}
    assert result["truncate_t"] is None and "gripper_timing" in result["metrics"]
    cut = ("detection.length_control=truncate", "detection.truncate_t=30", "metric=knn")
    done = run_main(audit_main, *common, *cut, f"paths.outputs={tmp_path / 'b'}", capture=capsys)
    assert done.returncode == 0, done.stderr
    truncated = json.loads(next((tmp_path / "b").rglob(AUDIT_RESULT)).read_text())
    assert truncated["truncate_t"] == 30
    scores = [pd.read_csv(next(p.rglob(SCORES))) for p in (tmp_path / "a", tmp_path / "b")]
    assert not np.allclose(scores[0]["knn"], scores[1]["score"])  # it scored other steps


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["detection.length_control=truncate", "detection.truncate_t=1000"], "longer than every demo"),
        (["detection.length_control=truncate", "detection.truncate_t=1"], "allowed integers >= 2"),
        (["detection.truncate_t=30"], "add detection.length_control=truncate"),
    ],
)
def test_a_bad_truncation_is_refused_before_anything_is_written(
    exported: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], options, message
) -> None:
    args = ("dataset.format=lerobot", f"dataset.path={exported['lerobot']}", "metric=knn", *options)
    done = run_main(audit_main, *args, f"paths.outputs={tmp_path / 'out'}", capture=capsys)
    assert done.returncode != 0 and message in done.stderr and "Traceback" not in done.stderr
    assert not list((tmp_path / "out").rglob(AUDIT_RESULT))


def test_a_severe_length_confound_warns_with_the_fix(caplog: pytest.LogCaptureFixture) -> None:
    from study.audit.app import _report_length

    severe = {"length_spearman": -0.9, "length_confound": "severe", "length_note": None}
    with caplog.at_level("INFO"):
        _report_length("smoothness", severe, None)
        _report_length("length", severe | {"length_spearman": 1.0}, None)  # length is length: no warning
        undefined = {"length_spearman": None, "length_confound": None, "length_note": "same length"}
        _report_length("knn", undefined, None)
    warnings = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert len(warnings) == 1 and "smoothness ranks episodes almost as their length" in warnings[0]
    assert "detection.length_control=truncate detection.truncate_t=" in warnings[0]
    assert "length: same length" in caplog.text
