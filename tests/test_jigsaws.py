"""JIGSAWS: the reader's columns, the meta-file labels, clear rejections, the sweep and its report.

JIGSAWS is licensed for academic research only, so no test reads it: each builds a miniature root in
the official release layout (<Task>/kinematics/AllGestures/<Trial>.txt, 76 whitespace-separated
columns; <Task>/meta_file_<Task>.txt, tab-separated) or in the GitHub mirror's (raw/, processed/),
filled with synthetic numbers. The column facts are typed from the release's readme (MTM-left
1-19, MTM-right 20-38, PSM-left 39-57, PSM-right 58-76; per manipulator: tip position 3,
rotation 9, linear velocity 3, angular velocity 3, gripper angle 1), not imported from the reader.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sklearn.metrics import roc_auc_score

from study.audit import columns
from study.audit.config import DatasetConfig, LabelsConfig
from study.audit.labels import read_labels
from study.checks import ConfigError
from study.data.formats import DatasetError, read_episodes
from study.metrics import metric_named
from study.pipeline.config import PROJECT_ROOT
from study.pipeline.layout import AUDIT_RESULT, SCORES
from study.report import jigsaws as report
from study.report import trial_stats as stats
from tests.conftest import cli

# 1-based official columns, from the JIGSAWS readme
PSM_RIGHT_POS, PSM_RIGHT_ROT, PSM_RIGHT_GRIP = (58, 59, 60), tuple(range(61, 70)), 76
PSM_LEFT_POS, PSM_LEFT_GRIP = (39, 40, 41), 57
MTM_RIGHT_POS, MTM_RIGHT_GRIP, MTM_LEFT_POS = (20, 21, 22), 38, (1, 2, 3)

# surgeon -> skill, and each trial's GRS (six sub-scores summing to it)
SKILL = {"B": "N", "C": "I", "D": "E", "E": "E", "F": "N"}
GRS = {
    "B001": 10, "B002": 12, "C001": 16, "C002": 18, "D001": 26, "D002": 24,
    "E001": 22, "E002": 28, "F001": 8, "F002": 14,
}  # fmt: skip


def _subscores(grs: int) -> list[int]:
    base, extra = divmod(grs, 6)
    return [base + (i < extra) for i in range(6)]


def meta_text(task: str, grs: dict[str, int] = GRS, skill: dict[str, str] = SKILL) -> str:
    """The official meta file's layout: name, skill code, GRS, six sub-scores, tab-separated, CRLF."""
    rows = [
        "\t".join([f"{task}_{t}", "", skill[t[0]], str(g), "", *map(str, _subscores(g))])
        for t, g in grs.items()
    ]
    return "\r\n".join(rows) + "\r\n\r\n"


def kinematics(rng: np.random.Generator, frames: int) -> np.ndarray:
    """Synthetic (frames, 76): a smooth random walk per column, so every metric has something to score."""
    return np.cumsum(rng.normal(0, 0.01, (frames, 76)), axis=0) + rng.normal(0, 1, 76)


def write_txt(path: Path, values: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join("     " + "     ".join(f"{v:.8f}" for v in row) for row in values) + "\n")


def official_root(root: Path, task: str = "Suturing", seed: int = 0) -> dict[str, np.ndarray]:
    """A miniature root in the release layout: one file per trial of GRS, lengths 60-150 frames."""
    rng, data = np.random.default_rng(seed), {}
    for trial in GRS:
        data[f"{task}_{trial}"] = kinematics(rng, int(rng.integers(60, 150)))
        write_txt(root / task / "kinematics" / "AllGestures" / f"{task}_{trial}.txt", data[f"{task}_{trial}"])
    (root / task / f"meta_file_{task}.txt").write_text(meta_text(task))
    return data


@pytest.fixture()
def root(tmp_path: Path) -> tuple[Path, dict[str, np.ndarray]]:
    return tmp_path / "JIGSAWS", official_root(tmp_path / "JIGSAWS")


def cols(values: np.ndarray, official: tuple[int, ...] | int) -> np.ndarray:
    return values[:, np.atleast_1d(np.asarray(official)) - 1]


def test_state_is_the_instruments_and_action_the_masters_in_the_official_columns(root) -> None:  # noqa: ANN001
    path, data = root
    episodes = read_episodes("jigsaws", path, task="Suturing")
    assert episodes.ids == tuple(sorted(data)) and episodes.fps == 30.0
    assert episodes.states[0].shape[1] == 26 and episodes.actions[0].shape[1] == 26
    for trial, s, a in zip(episodes.ids, episodes.states, episodes.actions, strict=True):
        raw = data[trial]
        np.testing.assert_allclose(s[:, 0:3], cols(raw, PSM_RIGHT_POS), atol=1e-8)  # smoothness's default
        np.testing.assert_allclose(s[:, 3:12], cols(raw, PSM_RIGHT_ROT), atol=1e-8)
        np.testing.assert_allclose(s[:, 12], raw[:, PSM_RIGHT_GRIP - 1], atol=1e-8)
        np.testing.assert_allclose(s[:, 13:16], cols(raw, PSM_LEFT_POS), atol=1e-8)
        np.testing.assert_allclose(s[:, 25], raw[:, PSM_LEFT_GRIP - 1], atol=1e-8)
        np.testing.assert_allclose(a[:, 0:3], cols(raw, MTM_RIGHT_POS), atol=1e-8)
        np.testing.assert_allclose(a[:, 12], raw[:, MTM_RIGHT_GRIP - 1], atol=1e-8)
        np.testing.assert_allclose(a[:, 13:16], cols(raw, MTM_LEFT_POS), atol=1e-8)
    assert episodes.state_names[:3] == ("psm_right_ee_pos_x", "psm_right_ee_pos_y", "psm_right_ee_pos_z")
    assert (
        episodes.state_names[12] == "psm_right_ee_gripper"
        and episodes.action_names[12] == "mtm_right_gripper"
    )


def test_the_mirror_layout_falls_back_to_the_processed_csv(tmp_path: Path, root) -> None:  # noqa: ANN001
    """raw/<task>/ where present; an absent or empty raw file is read from processed/<task>/<Trial>.csv."""
    official, data = root
    mirror = tmp_path / "mirror"
    names = [f"c{i}" for i in range(76)]
    for k, (trial, values) in enumerate(sorted(data.items())):
        if k % 3 != 1:
            write_txt(mirror / "raw" / "suturing" / f"{trial}.txt", values)
        if k % 3 == 2:  # an empty raw file beside its CSV
            (mirror / "raw" / "suturing" / f"{trial}.txt").write_text("")
        if k % 3 != 0:
            (mirror / "processed" / "suturing").mkdir(parents=True, exist_ok=True)
            frame = pd.DataFrame(np.round(values, 6), columns=names)
            frame.to_csv(mirror / "processed" / "suturing" / f"{trial}.csv", index=False)
    (mirror / "processed" / "trial_results").mkdir(parents=True)
    csv = ["trial,self_skil,grs_score,a,b,c,d,e,f"] + [
        ",".join([f"Suturing_{t}", SKILL[t[0]], str(g), *map(str, _subscores(g))]) for t, g in GRS.items()
    ]
    (mirror / "processed" / "trial_results" / "meta_file_Suturing.csv").write_text("\n".join(csv) + "\n")
    a = read_episodes("jigsaws", official, task="Suturing")
    b = read_episodes("jigsaws", mirror, task="Suturing")
    assert a.ids == b.ids
    for s, t in zip(a.states, b.states, strict=True):
        np.testing.assert_allclose(s, t, atol=1e-6)
    labels = read_labels(LabelsConfig(source="jigsaws"), b)
    assert labels.by_id["Suturing_D001"] == "E" and labels.values["Suturing_B002"] == 12


def test_skill_labels_default_to_experts_and_grs_keeps_the_number(root) -> None:  # noqa: ANN001
    path, _ = root
    episodes = read_episodes("jigsaws", path, task="Suturing")
    skill = read_labels(LabelsConfig(source="jigsaws", target="skill"), episodes)
    assert skill.positive == frozenset({"E"})
    assert {i: skill.by_id[i] for i in ("Suturing_B001", "Suturing_C002", "Suturing_E001")} == {
        "Suturing_B001": "N",
        "Suturing_C002": "I",
        "Suturing_E001": "E",
    }
    assert skill.values == {f"Suturing_{t}": float(g) for t, g in GRS.items()}
    grs = read_labels(LabelsConfig(source="jigsaws", target="grs"), episodes)
    low, high = np.quantile(list(GRS.values()), [1 / 3, 2 / 3])  # 14 and 22 here: at or below 14 is worse
    for trial, g in GRS.items():
        expected = "worse" if g <= low else "better" if g > high else "okay"
        assert grs.by_id[f"Suturing_{trial}"] == expected, (trial, g)
    assert grs.by_id["Suturing_F002"] == "worse" and grs.by_id["Suturing_E001"] == "okay"
    assert grs.positive == frozenset({"better", "clean"})
    cut = read_labels(LabelsConfig(source="jigsaws", target="grs", grs_threshold=20), episodes)
    assert {k for k, v in cut.by_id.items() if v == "better"} == {
        f"Suturing_{t}" for t, g in GRS.items() if g > 20
    }


def test_a_truncated_kinematics_file_names_the_file_and_line(root) -> None:  # noqa: ANN001
    path, data = root
    file = path / "Suturing" / "kinematics" / "AllGestures" / "Suturing_C001.txt"
    lines = file.read_text().splitlines()
    file.write_text("\n".join(lines[:-1] + [lines[-1][: len(lines[-1]) // 2]]) + "\n")  # cut mid-row
    with pytest.raises(DatasetError) as raised:
        read_episodes("jigsaws", path, task="Suturing")
    message = str(raised.value)
    assert str(file) in message and f"line {len(lines)}" in message and "not JIGSAWS's 76" in message
    assert "restore" in message


def test_a_labelled_trial_without_kinematics_is_an_error_or_skipped_by_option(root, capsys) -> None:  # noqa: ANN001
    path, _ = root
    (path / "Suturing" / "kinematics" / "AllGestures" / "Suturing_D002.txt").unlink()
    (path / "Suturing" / "kinematics" / "AllGestures" / "Suturing_E002.txt").write_text("")
    with pytest.raises(DatasetError) as raised:
        read_episodes("jigsaws", path, task="Suturing")
    message = str(raised.value)
    assert "Suturing_D002" in message and "Suturing_E002" in message and "meta_file_Suturing.txt" in message
    assert "dataset.jigsaws_missing=skip" in message
    capsys.readouterr()
    episodes = read_episodes("jigsaws", path, task="Suturing", missing="skip")
    assert "Suturing_D002" not in episodes.ids and "Suturing_E002" not in episodes.ids and len(episodes) == 8
    assert "left out: Suturing_D002, Suturing_E002" in capsys.readouterr().out


def test_kinematics_without_a_meta_row_are_read_as_unlabelled(root, capsys) -> None:  # noqa: ANN001
    path, _ = root
    rng = np.random.default_rng(3)
    write_txt(path / "Suturing" / "kinematics" / "AllGestures" / "Suturing_G001.txt", kinematics(rng, 80))
    (path / "Suturing" / "kinematics" / "AllGestures" / "Suturing_G002.txt").write_text(
        ""
    )  # empty, unlabelled
    episodes = read_episodes("jigsaws", path, task="Suturing")
    assert "Suturing_G001" in episodes.ids and "Suturing_G002" not in episodes.ids
    out = capsys.readouterr().out
    assert "unlabelled: Suturing_G001" in out and "unlabelled, empty, left out: Suturing_G002" in out
    labels = read_labels(LabelsConfig(source="jigsaws"), episodes)
    assert "Suturing_G001" not in labels.by_id and len(labels.by_id) == len(GRS)


@pytest.mark.parametrize(
    ("row", "expected"),
    [
        ("Suturing_B001\t\tX\t10\t\t2\t2\t2\t2\t1\t1", "unknown skill level 'X'"),
        ("Suturing_B001\t\tN\t10\t\t2\t2\t2\t2\t1", "8 fields"),  # one sub-score missing
        ("Suturing_B001\t\tN\t12\t\t2\t2\t2\t2\t1\t1", "sum to 10, not the GRS 12"),
        ("Knot_Tying_B001\t\tN\t10\t\t2\t2\t2\t2\t1\t1", "not a trial of this task"),
    ],
)
def test_a_bad_meta_row_names_the_file_the_line_and_the_fix(root, row: str, expected: str) -> None:  # noqa: ANN001
    path, _ = root
    meta = path / "Suturing" / "meta_file_Suturing.txt"
    lines = meta.read_text().splitlines()
    meta.write_text("\n".join([*lines[:2], row, *lines[2:]]) + "\n")
    with pytest.raises(DatasetError) as raised:
        read_episodes("jigsaws", path, task="Suturing")
    message = str(raised.value)
    assert str(meta) in message and "line 3" in message and expected in message, message
    if "skill" in expected:
        assert "E (expert), I (intermediate), N (novice)" in message


@pytest.mark.parametrize("task", ["suturing", "Knot_Tying", "Peg_Transfer"])
def test_a_wrong_or_absent_task_is_named_with_the_choices(root, task: str) -> None:  # noqa: ANN001
    path, _ = root
    with pytest.raises(DatasetError) as raised:
        read_episodes("jigsaws", path, task=task)
    message = str(raised.value)
    assert str(path) in message
    if task == "Knot_Tying":  # a real task this root lacks: says which it has
        assert "no folder Knot_Tying/" in message and "tasks here: Suturing" in message
    else:
        assert (
            f"{task!r} is not a JIGSAWS task" in message
            and "Suturing | Knot_Tying | Needle_Passing" in message
        )
    with pytest.raises(DatasetError, match="dataset.jigsaws_task is not set"):
        read_episodes("jigsaws", path)


def test_jigsaws_options_belong_to_the_jigsaws_format_only() -> None:
    with pytest.raises(ConfigError, match="dataset.jigsaws_task='Suturing' is out of range"):
        DatasetConfig(format="lerobot", path="x", jigsaws_task="Suturing")
    with pytest.raises(ConfigError, match="dataset.labels.target='time'"):
        LabelsConfig(source="jigsaws", target="time")
    assert DatasetConfig(format="jigsaws", path="x", jigsaws_task="Suturing").reader_options == {
        "task": "Suturing"
    }


def test_gripper_timing_on_a_rotation_column_is_a_warning_naming_the_gripper_columns(root) -> None:  # noqa: ANN001
    path, _ = root
    episodes = read_episodes("jigsaws", path, task="Suturing")
    (note,) = columns.warnings("gripper_timing", metric_named("gripper_timing"), episodes)
    assert "state column 6 (psm_right_ee_rot_r21)" in note and "12 (psm_right_ee_gripper)" in note
    assert "metric.state_column" in note
    assert columns.warnings("smoothness", metric_named("smoothness"), episodes) == []  # its ee is named


def test_the_cli_audits_a_root_and_rejects_a_bad_one_leaving_nothing(root, tmp_path: Path) -> None:  # noqa: ANN001
    path, data = root
    out = tmp_path / "outputs"
    args = ["dataset.format=jigsaws", f"dataset.path={path}", "dataset.jigsaws_task=Suturing"]
    args += ["dataset.labels.source=jigsaws", "metric=length", "rerun=off", f"paths.outputs={out}"]
    done = cli("study.audit", *args, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    (folder,) = (out / "audit").glob("JIGSAWS-*")  # the readable name and the path's hash
    scores = pd.read_csv(folder / "length" / SCORES)
    assert list(scores.columns) == ["episode_id", "score", "rank", "kept", "label", "grs"]
    truth = {t: len(v) for t, v in data.items()}
    assert dict(zip(scores["episode_id"], scores["score"], strict=True)) == truth  # no label slips
    assert scores.set_index("episode_id").loc["Suturing_D001", "grs"] == GRS["D001"]
    audit = json.loads((folder / "length" / AUDIT_RESULT).read_text())
    assert audit["detection"]["positive"] == ["E"] and audit["detection"]["n_labelled"] == len(GRS)
    (path / "Suturing" / "kinematics" / "AllGestures" / "Suturing_B001.txt").unlink()
    bad = cli("study.audit", *args[:-1], f"paths.outputs={tmp_path / 'bad'}", cwd=tmp_path)
    assert bad.returncode == 1 and "Suturing_B001" in bad.stderr and "jigsaws_missing=skip" in bad.stderr
    assert not (tmp_path / "bad").exists()


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`+audit_sweep=jigsaws` (3 tasks x 2 labels x every offline metric) on a miniature of three tasks."""
    base = tmp_path_factory.mktemp("jigsaws")
    for k, task in enumerate(("Suturing", "Knot_Tying", "Needle_Passing")):
        official_root(base / "root", task, seed=k)
    done = cli("study.audit", "-m", "+audit_sweep=jigsaws", f"dataset.path={base / 'root'}",
               f"paths.outputs={base / 'outputs'}", cwd=base)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return base / "outputs"


@pytest.mark.slow
def test_the_sweep_audits_every_task_and_label_into_a_folder_of_its_own(swept: Path) -> None:
    folders = sorted(p.name for p in report.audits_dir(swept).iterdir() if p.is_dir())
    assert folders == sorted(f"{t}_{label}" for t in report.TASKS for label in ("skill", "grs"))
    audits = report.load_audits(swept)
    assert [(a.task, a.target) for a in audits][:2] == [("Suturing", "grs"), ("Suturing", "skill")]
    first = audits[0]
    assert "gripper_timing" in first.left_out and "bc_loss" in first.metrics and "knn" in first.metrics
    table = report.audit_table(first, n_boot=50)
    length = table.set_index("metric").loc[report.LENGTH]
    # the baseline is minus the frames: its AUROC is that of shorter trials ranking as better
    frames, good = first.trials["frames"].to_numpy(), first.trials["good"].to_numpy()
    assert length["auroc"] == pytest.approx(roc_auc_score(good, -frames))
    assert length["auroc_low"] <= length["auroc"] <= length["auroc_high"]
    assert np.isnan(length["partial_spearman"])  # length given length: nothing left to correlate


def test_surgeon_statistics_keep_a_surgeons_trials_together_and_state_the_floor() -> None:
    trials = pd.DataFrame({"episode_id": [f"Suturing_{t}" for t in GRS]})
    trials["surgeon"] = [t[0] for t in GRS]
    trials["good"] = [SKILL[t[0]] == "E" for t in GRS]
    trials["grs"] = list(GRS.values())
    trials["frames"] = [100 + 10 * k for k in range(len(GRS))]
    trials["perfect"] = trials["grs"].astype(float)
    for rows in stats.surgeon_resamples(trials, 30, seed=1):
        picked = trials.iloc[rows]
        counts = picked.groupby("surgeon").size()
        assert (counts % 2 == 0).all(), "each surgeon's two trials are drawn together"
    p, floor = stats.permutation_p(trials, "perfect")
    assert floor == pytest.approx(1 / 10) and p == pytest.approx(floor)  # C(5, 2) = 10 choices of experts
    graded = trials.assign(good=trials["grs"] > 23)  # a label that varies within a surgeon: no permutation
    assert stats.permutation_p(graded, "perfect") is None
    score = trials["frames"].to_numpy(float)  # a score that is length only
    assert np.isnan(stats.partial_spearman(score, trials["grs"].to_numpy(float), score))
    noise = np.random.default_rng(0).normal(0, 1, len(score))
    mixed = stats.partial_spearman(
        trials["grs"].to_numpy(float) + noise, trials["grs"].to_numpy(float), score
    )
    assert mixed > 0.5  # what the GRS explains beyond length stays
    assert stats.auroc(trials["perfect"].to_numpy(), trials["good"].to_numpy()) == 1.0


def test_no_jigsaws_data_is_in_the_repository() -> None:
    """The licence: academic research only. No trial file, meta file or extract may be committed."""
    listed = subprocess.run(["git", "ls-files"], cwd=PROJECT_ROOT, capture_output=True, text=True, check=True)
    trial = re.compile(
        r"(Suturing|Knot_Tying|Needle_Passing)_[A-I]\d{3}|meta_file_|AllGestures|jigsaws-data", re.I
    )
    assert [f for f in listed.stdout.splitlines() if trial.search(Path(f).name) or "AllGestures" in f] == []


@pytest.mark.slow
def test_the_report_rewrites_the_readme_lines_from_the_audits(swept: Path, tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{report.README_START}\nold\n{report.README_END}\nrest\n")
    assert report.main(["--outputs", str(swept), "--n-boot", "50", "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "old" not in text and text.startswith("intro\n") and text.endswith("rest\n")
    table = pd.read_csv(report.audits_dir(swept) / report.SUMMARY)
    cells = int((table["metric"] != report.LENGTH).sum())
    beating = int((table.loc[table["metric"] != report.LENGTH, "auroc_vs_length_low"] > 0).sum())
    assert f"{beating} of {cells} (task, label, metric) cells beat the length baseline" in text
