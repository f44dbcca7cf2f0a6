"""testbed.episode_end=success: recorded demos stop just after their success test passes, on both
testbeds; the horizon default is untouched; detection.truncate_t=auto reads the success, no label."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from study.checks import ConfigError
from study.data.defects import HORIZON_END, DefectParams, RegimeConfig, make_dataset
from study.data.demos import CLEAN, Dataset, DefectLabel, Demo, LabelTable
from study.pipeline import detection
from study.pipeline.job import pool_key
from study.pipeline.run import main
from study.sim.env import SimConfig
from study.testbed import EpisodeEnd, NumpyTestbed, make_testbed

from .conftest import STRUCTURAL, SUBTLE, run_main

SUCCESS = EpisodeEnd("success", 5)
SIM = SimConfig(gripper="rigid")
TESTBED = NumpyTestbed(SIM)


def test_lengths_end_margin_steps_after_the_first_success_or_at_the_horizon() -> None:
    first = np.array([40, -1, 97, 0])
    assert list(SUCCESS.lengths(first, 100)) == [46, 100, 100, 6]
    assert list(HORIZON_END.lengths(first, 100)) == [100] * 4
    assert HORIZON_END.key() == {} and SUCCESS.key() == {
        "episode_end": {"mode": "success", "margin": 5, "success": "entry"}
    }
    with pytest.raises(ConfigError, match="testbed.episode_end='goal' is out of range: allowed horizon"):
        EpisodeEnd("goal")
    with pytest.raises(ConfigError, match="testbed.end_margin=-1"):
        EpisodeEnd("success", -1)


def _ends_in_success(demo: Demo, sim: SimConfig) -> bool:
    """The NumPy success test, by hand, on the last recorded state: resting in the goal disc, let go."""
    last = demo.states[-1]
    in_goal = np.linalg.norm(last[7:9] - np.asarray(sim.goal)) <= sim.goal_radius
    return bool(in_goal and np.isclose(last[9], sim.object_half_height) and last[6] < sim.contact_closure)


def test_numpy_clean_demos_stop_after_placing_and_early_releases_run_to_the_horizon() -> None:
    pool = make_dataset(STRUCTURAL, DefectParams(), TESTBED, 30, seed=4, end=SUCCESS)
    whole = make_dataset(STRUCTURAL, DefectParams(), TESTBED, 30, seed=4)
    for demo, full in zip(pool.demos, whole.demos, strict=True):
        label = pool.labels[demo.demo_id]
        np.testing.assert_array_equal(demo.states, full.states[: demo.length])  # the same run, cut
        if label.is_clean:
            assert demo.length < SIM.horizon and demo.succeeded and _ends_in_success(demo, SIM)
            assert not _ends_in_success(Demo("x", demo.states[:-6], demo.states, demo.actions), SIM)
        else:  # the block dropped in the carry never reaches the goal
            assert demo.length == SIM.horizon and not demo.succeeded and label.stop == SIM.horizon
    assert all(d.length == SIM.horizon for d in whole.demos) and all(
        d.succeeded for d in whole.demos if whole.labels[d.demo_id].is_clean
    )


def test_truncation_keeps_its_share_of_the_demos_own_length() -> None:
    pool = make_dataset(
        RegimeConfig("truncation", ["truncation"], 1.0), DefectParams(), TESTBED, 8, 6, SUCCESS
    )
    clean = make_dataset(RegimeConfig("clean", ["truncation"], 0.0), DefectParams(), TESTBED, 8, 6, SUCCESS)
    lo, hi = DefectParams().truncation_keep
    for demo in pool.demos:
        label = pool.labels[demo.demo_id]
        own = label.stop  # the success-ended length it was cut from
        assert own < SIM.horizon and lo - 0.01 <= demo.length / own <= hi + 0.01
    assert {d.length for d in clean.demos} <= set(range(40, SIM.horizon))


def test_the_default_pool_and_its_cache_key_are_those_of_before() -> None:
    a = make_dataset(SUBTLE, DefectParams(), TESTBED, 20, seed=9)
    b = make_dataset(SUBTLE, DefectParams(), TESTBED, 20, seed=9, end=HORIZON_END)
    for x, y in zip(a.demos, b.demos, strict=True):
        assert np.array_equal(x.states, y.states) and np.array_equal(x.actions, y.actions)
    key = pool_key(SUBTLE, DefectParams(), TESTBED, 20, 9)
    assert "episode_end" not in key and key != pool_key(SUBTLE, DefectParams(), TESTBED, 20, 9, SUCCESS)


def test_a_saved_pool_keeps_which_demos_succeeded(tmp_path: Path) -> None:
    pool = make_dataset(STRUCTURAL, DefectParams(), TESTBED, 10, seed=1, end=SUCCESS)
    pool.save(tmp_path / "pool.npz")
    loaded = Dataset.load(tmp_path / "pool.npz")
    assert [d.succeeded for d in loaded.demos] == [d.succeeded for d in pool.demos]
    assert any(d.succeeded for d in loaded.demos) and not all(d.succeeded for d in loaded.demos)


def test_fetch_demos_stop_after_the_goal_is_reached(compose) -> None:
    typed = OmegaConf.to_object(compose("testbed=fetch", "testbed.episode_end=success"))
    testbed = make_testbed(typed.testbed, typed.sim)
    pool = make_dataset(STRUCTURAL, typed.defects, testbed, 6, seed=2, end=typed.testbed.end)
    env = testbed.env()
    for demo in pool.demos:
        if pool.labels[demo.demo_id].is_clean:
            assert demo.length < testbed.horizon and demo.succeeded
            goal, block = demo.states[-1, 7:10], demo.states[-1, 4:7]
            assert np.linalg.norm(block - goal) < env.env.distance_threshold
        else:
            assert demo.length == testbed.horizon and not demo.succeeded


def _demos(lengths: list[int], succeeded: list[bool | None]) -> list[Demo]:
    return [
        Demo(f"d{i}", np.zeros((t, 2)), np.zeros((t, 2)), np.zeros((t, 2)), s)
        for i, (t, s) in enumerate(zip(lengths, succeeded, strict=True))
    ]


def test_auto_is_the_shortest_successful_demo_and_reads_no_label() -> None:
    auto = detection.DetectionConfig(length_control="truncate", truncate_t="auto")
    # a short failed demo is not the window: the shortest one that passed its success test is
    assert auto.steps(_demos([30, 60, 45, 100], [False, True, True, False])) == 45
    with pytest.raises(ConfigError, match="no demo of the pool passed its success test"):
        auto.steps(_demos([30, 100], [False, False]))
    with pytest.raises(ConfigError, match="do not record it: give the steps"):
        auto.steps(_demos([30, 100], [None, True]))
    demos = _demos([50, 80, 100], [True, True, False])
    pool = Dataset(tuple(demos), LabelTable({d.demo_id: DefectLabel(CLEAN) for d in demos}))
    assert [d.length for d in detection.shown_pool(pool, auto).demos] == [50, 50, 50]
    with pytest.raises(ConfigError, match="allowed integers >= 2 .*, or auto"):
        detection.DetectionConfig(length_control="truncate", truncate_t="shortest")


def test_a_success_ended_sweep_reports_the_confound_and_its_truncated_control(tmp_path: Path, capsys) -> None:
    common = ("metric=length", "regime=structural", "scale=smoke", "stage=detect")
    common += ("testbed.episode_end=success",)
    done = run_main(main, *common, f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode == 0, done.stderr
    cut = ("detection.length_control=truncate", "detection.truncate_t=auto")
    assert run_main(main, *common, *cut, f"paths.outputs={tmp_path}", capture=capsys).returncode == 0
    results = {r["variant"]: r for r in map(json.loads, map(Path.read_text, tmp_path.rglob("result.json")))}
    uncontrolled = results["stage=detect,testbed.episode_end=success"]
    assert uncontrolled["auroc"] == 0.0 and uncontrolled["length_confound"] == "severe"  # longer = defective
    truncated = next(r for v, r in results.items() if "truncate" in v)
    assert truncated["auroc"] == 0.5 and 40 <= truncated["truncate_t"] < 100  # length alone tells nothing


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("testbed.episode_end=goal", "testbed.episode_end='goal'"),
        ("testbed.end_margin=-2", "testbed.end_margin"),
    ],
)
def test_a_bad_episode_end_is_refused_before_any_work(tmp_path: Path, capsys, override: str, message: str):
    done = run_main(main, "metric=knn", "scale=smoke", override, f"paths.outputs={tmp_path}", capture=capsys)
    assert done.returncode != 0 and message in done.stderr and not (tmp_path / "runs").exists()


def test_a_block_that_starts_inside_the_goal_does_not_end_its_demo_at_once() -> None:
    from study.testbed.episode_end import record_entries

    first, before = np.full(3, -1), np.zeros(3, bool)
    steps = [[True, False, False], [True, False, True], [False, True, True], [True, True, True]]
    for t, now in enumerate(np.array(steps)):
        record_entries(first, now, before, t)
        before = now
    # episode 0 started at the goal, left it (lifted) and came back at state 3; 1 and 2 entered at 2 and 1
    assert list(first) == [3, 2, 1]
