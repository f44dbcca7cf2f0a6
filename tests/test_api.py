"""The Python API (`from study import audit`): the CLI's audit as calls, its frame the CLI's scores.

Each check compares with the CLI run in this process (`study.audit.app.main` on the arguments
`python -m study.audit` takes) on the same small LeRobot and robomimic files.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study import audit
from study.audit.app import main as audit_main
from study.data.demos import Dataset
from study.data.formats import filter_keys
from study.data.formats.lerobot_write import FileLayout
from study.data.formats.pool import export_pool
from study.pipeline.layout import AUDIT_RESULT, DROP_LIST, SCORES
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed
from tests.conftest import run_main

API_DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"
N = 24  # episodes: enough for knn's five neighbours and a keep-list of both kinds


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory, subtle_pool: Dataset) -> dict[str, Path]:
    """The first N demos of the subtle pool in both formats, with labels.csv."""
    demos = subtle_pool.demos[:N]
    pool = Dataset(demos, type(subtle_pool.labels)({d.demo_id: subtle_pool.labels[d.demo_id] for d in demos}))
    out = tmp_path_factory.mktemp("api")
    layout = FileLayout(episodes_per_file=8)
    return export_pool(pool, out, "api", NumpyTestbed(SimConfig()), ("lerobot", "robomimic"), layout)


def _cli_audit(capsys, tmp_path: Path, fmt: str, path: Path, *extra: str) -> Path:
    """The CLI's single-metric knn audit; returns its folder (the one holding audit.json)."""
    outputs = tmp_path / "cli"
    args = [f"dataset.format={fmt}", f"dataset.path={path}", "metric=knn", f"paths.outputs={outputs}"]
    done = run_main(audit_main, *args, "rerun=off", *extra, capture=capsys)
    assert done.returncode == 0, done.stderr[-3000:]
    (result,) = outputs.rglob(AUDIT_RESULT)
    return result.parent


@pytest.mark.parametrize("fmt", ["lerobot", "robomimic"])
def test_score_equals_the_cli_scores_episode_by_episode(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], fmt: str
) -> None:
    frame = audit.score(files[fmt], format=fmt, metrics=["knn", "length"], keep_fraction=0.75)
    folder = _cli_audit(capsys, tmp_path, fmt, files[fmt], "dataset.keep_fraction=0.75")
    cli = pd.read_csv(folder / SCORES, dtype={"episode_id": str}).set_index("episode_id")
    assert len(frame) == N and set(frame["episode_id"]) == set(cli.index)
    by_id = frame.set_index("episode_id").loc[cli.index]
    np.testing.assert_array_equal(by_id["knn"].to_numpy(), cli["score"].to_numpy())  # bit for bit
    np.testing.assert_array_equal(by_id["knn_rank"].to_numpy(), cli["rank"].to_numpy())
    np.testing.assert_array_equal(by_id["knn_kept"].to_numpy(), cli["kept"].to_numpy())
    assert list(frame.columns[:7]) == [
        "episode_id", "knn", "knn_rank", "knn_kept", "length", "length_rank", "length_kept"
    ]  # fmt: skip
    assert frame["knn_kept"].sum() == 18  # round(0.75 * 24)
    assert not frame["knn"].equals(frame["length"]), "each metric its own column"


def test_labels_come_with_the_frame(files: dict[str, Path]) -> None:
    labels = {"source": "csv", "csv": str(files["labels"]), "positive": ["clean"]}
    frame = audit.score(files["robomimic"], format="robomimic", metrics=["knn"], labels=labels)
    truth = pd.read_csv(files["labels"]).set_index("episode_id")["label"]
    ids = frame["episode_id"].str.removeprefix("demo_").astype(int)
    assert list(frame["label"]) == list(truth.loc[ids])  # each label on its own episode
    assert frame.attrs["audit"]["result"]["per_metric"]["knn"]["detection"]["n_labelled"] == N


def test_keep_adds_a_column_and_leaves_the_score_time_one(files: dict[str, Path]) -> None:
    frame = audit.score(files["lerobot"], metrics=["knn", "length"])
    same = audit.keep(frame, fraction=0.8, by="knn")
    assert same["keep_knn"].equals(frame["knn_kept"])  # the audit's own fraction: the audit's keep-list
    half = audit.keep(frame, fraction=0.5, by="length")
    assert half["keep_length"].sum() == 12 and half["length_kept"].equals(frame["length_kept"])
    assert half.loc[half["keep_length"], "length"].min() >= half.loc[~half["keep_length"], "length"].max()
    with pytest.raises(ValueError, match="by='iforest': the frame holds the scores of knn, length"):
        audit.keep(frame, by="iforest")


def test_lerobot_keep_lists_are_the_cli_s(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frame = audit.score(files["lerobot"], metrics=["knn"])
    exports = audit.write_keep_lists(frame, tmp_path / "api")
    folder = _cli_audit(capsys, tmp_path, "lerobot", files["lerobot"])
    cli = json.loads((folder / AUDIT_RESULT).read_text())["exports"]
    assert (tmp_path / "api" / DROP_LIST).read_text() == (folder / DROP_LIST).read_text()
    assert (
        exports["lerobot_command"] == cli["lerobot_command"]
        and "lerobot-edit-dataset" in cli["lerobot_command"]
    )
    half = audit.keep(frame, fraction=0.5)
    audit.write_keep_lists(half, tmp_path / "half")
    assert len(json.loads((tmp_path / "half" / DROP_LIST).read_text())) == 12


def test_robomimic_keep_lists_are_the_cli_s(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frame = audit.keep(audit.score(files["robomimic"], format="robomimic"), fraction=0.5)
    exports = audit.write_keep_lists(frame, tmp_path / "api")
    assert exports["filter_key"] == "mask/audit_knn"
    masks = filter_keys(Path(exports["filter_key_file"]))
    kept = frame.loc[frame["keep_knn"], "episode_id"]
    assert sorted(masks["audit_knn"]) == sorted(kept) and len(kept) == 12
    whole = audit.write_keep_lists(frame, tmp_path / "api", column="knn_kept", filter_key="cli_{metric}")
    folder = _cli_audit(
        capsys, tmp_path, "robomimic", files["robomimic"], f"export.copy_to={tmp_path}/c.hdf5"
    )
    cli = json.loads((folder / AUDIT_RESULT).read_text())["exports"]
    ours = filter_keys(Path(whole["filter_key_file"]))["cli_knn"]
    assert sorted(ours) == sorted(filter_keys(Path(cli["filter_key_file"]))["audit_knn"])


def test_bad_calls_name_the_option_and_the_fix(files: dict[str, Path]) -> None:
    with pytest.raises(ValueError, match=r"metrics=\['knm'\] — knm: choose from .*knn"):
        audit.score(files["lerobot"], metrics=["knm"])
    with pytest.raises(ValueError, match=r"keep_fractoin=0.5 is not a dataset option.*keep_fraction"):
        audit.score(files["lerobot"], keep_fractoin=0.5)
    with pytest.raises(ValueError, match=r"carries no audit.*audit.score returned"):
        audit.keep(pd.DataFrame({"episode_id": ["0"], "knn": [1.0]}), by="knn")


def _example() -> str:
    """The one Python block of docs/api.md: the README's example."""
    (block,) = re.findall(r"```python\n(.*?)```", API_DOC.read_text(), flags=re.DOTALL)
    return block


@pytest.mark.parametrize("fmt", ["lerobot", "robomimic"])
def test_the_documented_example_runs(files: dict[str, Path], tmp_path: Path, fmt: str) -> None:
    code = _example()
    assert len([line for line in code.splitlines() if line.strip()]) == 5  # the README shows five
    scope = {"path": str(files[fmt]), "fmt": fmt, "out": str(tmp_path / "out")}
    exec(compile(code, str(API_DOC), "exec"), scope)  # noqa: S102  (the documentation's own lines)
    frame = scope["frame"]
    assert {"knn", "alignment", "knn_rank", "alignment_kept", "keep_knn"} <= set(frame.columns)
    written = {p.name for p in (tmp_path / "out").iterdir()}
    assert (DROP_LIST in written) if fmt == "lerobot" else ("curated.hdf5" in written)
    assert "report.html" in written


def test_the_readme_shows_the_example_the_tests_run() -> None:
    """The README's Python block is docs/api.md's, which `test_the_documented_example_runs` executes."""
    readme = (API_DOC.parents[1] / "README.md").read_text()
    (documented,) = re.findall(r"```python\n(.*?)```", API_DOC.read_text(), flags=re.DOTALL)
    assert re.findall(r"```python\n(.*?)```", readme, flags=re.DOTALL) == [documented]
