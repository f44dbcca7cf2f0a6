"""A metric from a user's own package: the searchpath plugin path, the interface check, the scorecard.

The example package `examples/own_metric` (a jerk score) runs through the real CLI with
`hydra.searchpath=[pkg://own_metric.conf]`, made importable by PYTHONPATH as a user's clean
clone would (`pip install -e examples/own_metric` works the same way).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.data.formats.lerobot_write import FileLayout
from study.data.formats.pool import export_pool
from study.metrics.interface import RULES, InterfaceError, check_behaviour, check_declaration
from study.pipeline import layout
from study.pipeline.config import PROJECT_ROOT
from study.pipeline.job import load_pool
from study.pipeline.run import build_spec
from study.report import scorecard
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

EXAMPLE = PROJECT_ROOT / "examples" / "own_metric"
sys.path.insert(0, str(EXAMPLE))  # the test process reads the example's class as the CLI does
from own_metric import Jerk  # noqa: E402

from .conftest import cli  # noqa: E402

SEARCHPATH = "hydra.searchpath=[pkg://own_metric.conf]"
ENV = os.environ | {  # the example package importable, as a user installs it
    "RERUN_ANALYTICS": "0",
    "HYDRA_FULL_ERROR": "0",
    "PYTHONPATH": os.pathsep.join([str(EXAMPLE), str(PROJECT_ROOT)]),
}
SEEDS = (0, 1)
CONDITIONS = ("jerk", "knn", "oracle", "none")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The issue's command at smoke scale: `-m metric=... +experiment=paper` through the searchpath,
    on one regime and two seeds (8 jobs, the batched launcher in this process)."""
    outputs = tmp_path_factory.mktemp("own_metric")
    done = cli(
        "study.run",
        "-m",
        f"metric={','.join(CONDITIONS)}",
        "+experiment=paper",
        "regime=subtle",
        f"seed={','.join(map(str, SEEDS))}",
        "scale=smoke",
        "rerun=off",
        "hydra.launcher.n_jobs=1",
        SEARCHPATH,
        f"paths.outputs={outputs}",
        env=ENV,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return outputs


def test_the_example_yaml_composes_through_the_searchpath(compose) -> None:
    cfg = compose("metric=jerk", "sim.dt=0.1", SEARCHPATH)
    assert cfg.metric._target_ == "own_metric.jerk.Jerk" and cfg.metric.name == "jerk"
    assert cfg.metric.rate_hz == pytest.approx(10.0)  # follows the simulator's control period
    assert "k" not in cfg.metric  # none of kNN's parameters leak into a user's metric


def test_the_example_differentiates_at_the_testbeds_own_rate(compose) -> None:
    fetch = compose("metric=jerk", "testbed=fetch", SEARCHPATH)
    assert fetch.testbed.dt != fetch.sim.dt  # else this test could not tell the two apart
    assert fetch.metric.rate_hz == pytest.approx(1 / fetch.testbed.dt)


def test_the_example_runs_with_its_own_folder_and_results_row(sweep: Path) -> None:
    results = pd.read_parquet(layout.results_path(sweep))
    jerk = results[results["metric"] == "jerk"]
    assert sorted(jerk["seed"]) == list(SEEDS)
    assert (jerk["variant"] == "").all()  # the YAML is its own baseline: no `metric._target_=` segment
    assert jerk["auroc"].between(0, 1).all() and jerk["success_rate"].notna().all()
    for seed in SEEDS:
        folder = layout.job_dir(sweep, "smoke", "subtle", "jerk", seed)
        assert (folder / layout.RESULT).is_file()
        assert "_target_: own_metric.jerk.Jerk" in (folder / layout.CONFIG).read_text()


def test_the_jobs_scores_are_the_example_metric_on_the_pool(compose, sweep: Path) -> None:
    """scores.csv is Jerk.score of the job's own pool, demo by demo (rebuilt from the cache key)."""
    cfg = compose("regime=subtle", "scale=smoke", "seed=0", f"paths.outputs={sweep}")
    spec = build_spec(cfg, Path("unused"))  # the pool does not depend on the metric
    pool = load_pool(spec)
    saved = pd.read_csv(layout.job_dir(sweep, "smoke", "subtle", "jerk", 0) / layout.SCORES)
    expected = pd.Series(Jerk(rate_hz=1 / spec.sim.dt).score(pool.views()), index=pool.ids)
    assert np.allclose(saved.set_index("demo_id")["score"].loc[pool.ids], expected, rtol=1e-12)


# --- the interface rules, one broken class each --------------------------------------------------


class Base:
    def __init__(self, name: str = "broken") -> None:
        self.name = name

    def score(self, views):
        return np.array([-np.abs(v.actions).mean() for v in views])


class Nameless(Base):
    def __init__(self) -> None:
        self.name = ""


class NoScore:
    name = "broken"


class OneNumber(Base):
    def score(self, views):
        return float(super().score(views).mean())


class OneShort(Base):
    def score(self, views):
        return super().score(views)[:-1]


class NotANumber(Base):
    def score(self, views):
        out = super().score(views)
        out[3] = np.nan
        return out


class Unseeded(Base):
    def score(self, views):
        return super().score(views) + np.random.default_rng().normal(size=len(views))


class Positional(Base):
    def score(self, views):
        return super().score(views) + 0.01 * np.arange(len(views))


class PoolRelative(Base):
    """Compares each demo with the pool as a set (a z-score): order-invariant, so it passes."""

    def score(self, views):
        raw = super().score(views)
        return (raw - raw.mean()) / raw.std()


@pytest.mark.parametrize(
    ("metric", "name", "rule"),
    [
        (Nameless(), "broken", "name"),
        (Base("other"), "broken", "name"),
        (Base("knn"), "knn", "unique name"),
        (NoScore(), "broken", "score method"),
    ],
)
def test_a_broken_declaration_names_its_rule(metric: object, name: str, rule: str) -> None:
    with pytest.raises(InterfaceError, match=f"rule '{rule}'") as caught:
        check_declaration(metric, name, taken=("knn", "oracle", "none"))
    assert caught.value.rule == rule and RULES[rule] in str(caught.value)


@pytest.mark.parametrize(
    ("metric", "rule"),
    [
        (OneNumber(), "one score per demo"),
        (OneShort(), "one score per demo"),
        (NotANumber(), "finite"),
        (Unseeded(), "deterministic"),
        (Positional(), "order-invariant"),
    ],
)
def test_a_broken_score_names_its_rule(subtle_pool, metric: Base, rule: str) -> None:
    with pytest.raises(InterfaceError, match=f"rule '{rule}'") as caught:
        check_behaviour(metric, subtle_pool.views()[:24], seed=0)
    assert caught.value.rule == rule


@pytest.mark.parametrize("metric", [Jerk(), PoolRelative()], ids=["jerk", "pool-relative"])
def test_metrics_that_keep_the_interface_pass(subtle_pool, metric: Base) -> None:
    check_declaration(metric, metric.name, taken=("knn",))
    check_behaviour(metric, subtle_pool.views()[:24], seed=0)


BROKEN_PACKAGE = {
    "broken_metric/__init__.py": "",
    "broken_metric/metrics.py": (
        "import numpy as np\n\n"
        "class Positional:\n"
        "    def __init__(self, name):\n"
        "        self.name = name\n\n"
        "    def score(self, views):\n"
        "        return np.arange(len(views), dtype=float)\n\n"
        "class Shapeless(Positional):\n"
        "    def score(self, views):\n"
        "        return np.zeros((len(views), 2))\n"
    ),
    "conf/metric/positional.yaml": "_target_: broken_metric.metrics.Positional\nname: positional\n",
    "conf/metric/shapeless.yaml": "_target_: broken_metric.metrics.Shapeless\nname: shapeless\n",
}


def test_the_cli_rejects_a_broken_class_before_any_work(tmp_path: Path) -> None:
    """Two broken metrics from a file:// searchpath: each job is rejected with its rule named,
    the sweep exits non-zero, and no pool, score, policy or result is written."""
    for relative, text in BROKEN_PACKAGE.items():
        (tmp_path / "pkg" / relative).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "pkg" / relative).write_text(text)
    outputs = tmp_path / "outputs"
    env = ENV | {"PYTHONPATH": os.pathsep.join([str(tmp_path / "pkg"), str(PROJECT_ROOT)])}
    common = ["scale=smoke", "rerun=off", f"hydra.searchpath=[file://{tmp_path / 'pkg' / 'conf'}]"]
    done = cli("study.run", "-m", "metric=positional,shapeless", *common, f"paths.outputs={outputs}", env=env)
    assert done.returncode != 0
    log = done.stdout + done.stderr
    assert "rule 'order-invariant'" in log and "rule 'one score per demo'" in log
    for name, rule in (("positional", "order-invariant"), ("shapeless", "one score per demo")):
        folder = layout.job_dir(outputs, "smoke", "subtle", name, 42)
        # .lock: a rejection is recorded only while holding the folder (study.pipeline.run.begin_job)
        assert {p.name for p in folder.iterdir()} <= {"failure.json", "traceback.txt", "run.log", ".lock"}
        failure = json.loads((folder / layout.FAILURE).read_text())
        assert failure["status"] == "rejected" and f"rule '{rule}'" in failure["error"]
    assert not layout.cache_dir(outputs).exists()  # the job's pool was never built

    single = cli("study.run", "metric=positional", *common, f"paths.outputs={tmp_path / 'single'}", env=env)
    assert single.returncode == 1 and "config rejected" in single.stderr
    assert "rule 'order-invariant'" in single.stderr
    assert not (layout.runs_dir(tmp_path / "single") / "smoke").exists()


# --- the scorecard --------------------------------------------------------------------------------


def test_the_scorecard_puts_the_metric_beside_the_studys(sweep: Path) -> None:
    written = scorecard.build(sweep, "jerk", n_boot=300)
    table = pd.read_csv(written["study"])
    assert set(table["metric"]) == set(CONDITIONS) and set(table["regime"]) == {"subtle"}
    results = pd.read_parquet(layout.results_path(sweep))
    row = table.set_index("metric").loc["jerk"]
    assert row["auroc"] == pytest.approx(results.loc[results["metric"] == "jerk", "auroc"].mean())
    assert row["auroc_low"] <= row["auroc"] <= row["auroc_high"] and row["family"] == "user"
    knn = table.set_index("metric").loc["knn"]
    assert {row["auroc_rank"], knn["auroc_rank"]} == {1, 2} and row["n_detectors"] == 2
    assert (row["auroc_rank"] == 1) == (row["auroc"] > knn["auroc"])
    assert np.isnan(table.set_index("metric").loc["oracle", "auroc_rank"])  # references are not ranked
    assert "| **jerk** |" in written["markdown"].read_text()


def _results(**columns: list) -> pd.DataFrame:
    return pd.DataFrame(columns).assign(scale="smoke", variant="", stage="full")


def test_scorecard_groups_by_the_axes_the_table_has_and_pairs_seeds() -> None:
    """Two testbeds: the target is best on one, worst on the other; seed 2 (target absent) is left out,
    and a testbed the target never ran on gets no group."""
    rows = []
    for testbed, target_auroc in (("rigid", 0.9), ("compliant", 0.3)):
        for seed in (0, 1, 2):
            for metric, value in (("mine", target_auroc), ("knn", 0.6), ("length", 0.5)):
                if metric == "mine" and seed == 2:
                    continue
                rows.append((testbed, seed, metric, value + 0.01 * seed, 0.5))
    rows += [("other", 0, "knn", 0.7, 0.5)]
    testbed, seed, metric, auroc, success = map(list, zip(*rows, strict=True))
    results = _results(
        regime=["subtle"] * len(rows), testbed=testbed, seed=seed, metric=metric, auroc=auroc
    ).assign(success=[100 * s for s in success])
    table = scorecard.study_table(results, "mine", n_boot=200)
    assert set(table["testbed"]) == {"rigid", "compliant"}
    mine = table[table["metric"] == "mine"].set_index("testbed")
    assert mine.loc["rigid", "auroc_rank"] == 1 and mine.loc["compliant", "auroc_rank"] == 3
    knn = table[table["metric"] == "knn"].set_index("testbed")
    assert knn.loc["rigid", "auroc"] == pytest.approx(0.605)  # seeds 0 and 1 only: paired with mine
    assert (table["n_seeds"] == 2).all()
    assert list(table.columns[:2]) == ["regime", "testbed"]


def test_scorecard_of_a_metric_with_no_numbers_is_a_clear_error(sweep: Path, tmp_path: Path) -> None:
    with pytest.raises(scorecard.ScorecardError, match="metric 'spectral' has no finished job") as caught:
        scorecard.build(sweep, "spectral")
    assert "jerk" in str(caught.value)  # the metrics it did find
    assert not layout.scorecard_dir(sweep, "spectral").exists()
    assert scorecard.main(["--metric", "spectral", "--outputs", str(sweep)]) == 2


def test_scorecard_from_the_audit_of_a_users_dataset(subtle_pool, tmp_path: Path) -> None:
    """Audit an exported pool with the example and two study metrics (the real audit CLI, through
    the searchpath), then score: the example's AUROC is audit.json's, with a CI and a rank."""
    written = export_pool(
        subtle_pool, tmp_path / "export", "pool", NumpyTestbed(SimConfig()), ("robomimic",), FileLayout()
    )
    outputs = tmp_path / "outputs"
    done = cli(
        "study.audit",
        "-m",
        "dataset.format=robomimic",
        f"dataset.path={written['robomimic']}",
        "metric=jerk,knn,length",
        "dataset.labels.source=csv",
        f"dataset.labels.csv={written['labels']}",
        "dataset.labels.positive=[clean]",
        "rerun=off",
        "export.robomimic=off",
        SEARCHPATH,
        f"paths.outputs={outputs}",
        env=ENV,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    built = scorecard.build(outputs, "jerk", n_boot=300)
    table = pd.read_csv(built["audit"]).set_index("metric")
    assert set(table.index) == {"jerk", "knn", "length"}
    (folder,) = (outputs / "audit").glob("pool_robomimic-*")  # the readable name and the path's hash
    audit = json.loads((folder / "jerk" / layout.AUDIT_RESULT).read_text())
    assert table.loc["jerk", "auroc"] == pytest.approx(audit["detection"]["auroc"])
    assert table.loc["jerk", "auroc_low"] <= table.loc["jerk", "auroc"] <= table.loc["jerk", "auroc_high"]
    assert table.loc["jerk", "keep_overlap"] == 1.0 and table.loc["knn", "keep_overlap"] < 1.0
    by_auroc = table["auroc"].rank(ascending=False, method="min")
    assert (table["auroc_rank"] == by_auroc).all()
    assert f"dataset `{folder.name}`" in built["markdown"].read_text()  # the folder: unique per file
