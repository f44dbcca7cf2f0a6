"""The Fetch testbed (MuJoCo, gymnasium-robotics): its expert, determinism, the five injectors
closed loop, and one smoke sweep through the CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from study.data.defects import DefectParams, RegimeConfig, make_dataset, make_plan, run_expert
from study.testbed import make_testbed
from study.testbed.fetch import FetchTestbed
from tests.test_recording import column, read

ROOT = Path(__file__).resolve().parents[1]
B = 8  # episodes per check: a few seconds of MuJoCo


@pytest.fixture(scope="module")
def fetch(compose) -> tuple[FetchTestbed, DefectParams]:
    """The testbed and injector options `testbed=fetch` composes (conf/testbed/fetch.yaml)."""
    typed = OmegaConf.to_object(compose("testbed=fetch"))
    return make_testbed(typed.testbed, typed.sim), typed.defects


def expert_run(testbed: FetchTestbed, params: DefectParams, injector: str, seed: int = 2):
    """B episodes of the expert under one injector, on the same reset seeds for every injector."""
    plan, _ = make_plan(np.full(B, injector, dtype=object), params, testbed, np.random.default_rng(1))
    return run_expert(testbed, np.random.default_rng(seed), plan), plan


@pytest.fixture(scope="module")
def clean(fetch):
    return expert_run(*fetch, "clean")[0]


def test_the_composed_testbed_is_fetch_with_its_layout(fetch) -> None:
    testbed, params = fetch
    assert testbed.name == "fetch" and testbed.horizon == 60
    assert (testbed.layout.state_dim, testbed.layout.obs_dim, testbed.layout.action_dim) == (10, 11, 4)
    assert params.release_x == pytest.approx(0.3)  # fetch.yaml's release point: a share of the carry


def test_the_expert_succeeds_on_a_fixed_seed_set(clean) -> None:
    assert clean.success.all()
    assert clean.states.shape == (B, 60, 10) and clean.observations.shape == (B, 60, 11)


def test_same_seeds_give_the_same_states_whatever_the_batch(fetch, clean) -> None:
    testbed, params = fetch
    again, _ = expert_run(testbed, params, "clean")
    np.testing.assert_array_equal(again.states, clean.states)
    np.testing.assert_array_equal(again.actions, clean.actions)
    starts = testbed.sample_starts(np.random.default_rng(2), B)
    env, expert = testbed.env(), testbed.expert()
    state, _ = env.reset(starts[3:4]), expert.reset(1)
    for t in range(testbed.horizon):  # episode 3 alone, no noise drawn: the same physics as in the batch
        np.testing.assert_array_equal(state.physical()[0], clean.states[3, t])
        state = env.step(state, env.clip_action(expert.act(state)))


def test_perception_noise_touches_only_the_block_in_the_observation(fetch, clean) -> None:
    layout = fetch[0].layout
    error = clean.observations[:, :, layout.object_position] - clean.states[:, :, layout.object_position]
    assert 0.02 < error.std() < 0.04  # obs_noise 0.03
    np.testing.assert_array_equal(clean.observations[:, :, :4], clean.states[:, :, :4])  # gripper, closure
    np.testing.assert_array_equal(clean.observations[:, :, 7:10], clean.states[:, :, 7:10])  # goal


def test_early_release_opens_the_fingers_in_the_carry_and_the_block_falls(fetch, clean) -> None:
    testbed, params = fetch
    layout = testbed.layout
    released, _ = expert_run(testbed, params, "early_release")
    assert (released.release_step > 0).all()
    height = released.states[:, :, layout.object_position][:, :, 2] - testbed.rest_height
    clean_height = clean.states[:, :, layout.object_position][:, :, 2] - testbed.rest_height
    rows = np.arange(B)
    at = released.release_step
    assert (released.actions[rows, at, layout.gripper_target] == layout.gripper_open).all()
    assert (released.states[rows, at + 3, layout.gripper] < 0.1).all()  # the fingers are open
    assert (height[rows, at] > 0.04).all()  # let go in the air, lifted above the table
    landed = np.array([np.flatnonzero(height[b, at[b] :] < 0.01)[:1] for b in rows], dtype=object)
    assert all(len(steps) == 1 and steps[0] <= 10 for steps in landed)  # on the table within 0.4 s
    assert (height[:, -1] < 0.01).all()  # and it stays there to the end
    in_the_air = clean_height[:, -1] > 0.04  # the clean run holds the block at a goal in the air
    assert in_the_air.any() and not released.success[in_the_air].any()
    assert released.success.mean() <= 0.5 < clean.success.mean()


def test_action_noise_and_tremor_move_the_arm_and_leave_the_fingers_alone(fetch, clean) -> None:
    testbed, params = fetch
    layout = testbed.layout
    for injector in ("action_noise", "tremor"):
        run, plan = expert_run(testbed, params, injector)
        assert np.abs(plan.offsets[:, :, layout.translation]).max() > 0, injector
        assert (plan.offsets[:, :, layout.gripper_target] == 0).all(), injector
        moved = run.states[:, :, layout.ee_position] - clean.states[:, :, layout.ee_position]
        assert np.abs(moved).max() > 1e-3, injector
    _, tremor = expert_run(testbed, params, "tremor")
    spectrum = np.abs(np.fft.rfft(tremor.offsets[0, :, 0]))
    frequencies = np.fft.rfftfreq(testbed.horizon, d=testbed.dt)
    assert frequencies[spectrum.argmax()] == pytest.approx(params.tremor_hz, abs=0.5)
    # metres in the config, the env's unit (5 cm) in the actions: amplitude 5 mm -> 0.1
    assert np.abs(tremor.offsets[:, :, layout.translation]).max() <= params.tremor_amplitude / 0.05 + 1e-12


def test_detour_replays_the_last_moves_backwards_in_the_carry(fetch, clean) -> None:
    testbed, params = fetch
    layout = testbed.layout
    detour, _ = expert_run(testbed, params, "detour")
    assert (detour.detour_step > 0).all()
    for b, start in enumerate(detour.detour_step):
        for k in range(params.detour_steps):
            replayed = detour.actions[b, start + k, layout.motion]
            np.testing.assert_allclose(replayed, -detour.actions[b, start - 1 - k, layout.motion])
    assert detour.success.all()  # the expert recovers from the loop


def test_truncation_cuts_a_fetch_demo_to_about_half(fetch) -> None:
    testbed, params = fetch
    pool = make_dataset(RegimeConfig("truncation", ["truncation"], 1.0), params, testbed, 3, seed=5)
    lengths = [d.length for d in pool.demos]
    lo, hi = params.truncation_keep
    assert all(round(lo * testbed.horizon) <= n <= round(hi * testbed.horizon) for n in lengths)
    assert all(pool.labels[i].defect == "truncation" for i in pool.ids)


@pytest.mark.slow
def test_a_fetch_smoke_sweep_runs_end_to_end(tmp_path: Path) -> None:
    command = [
        sys.executable, "-m", "study.run", "-m", "testbed=fetch", "metric=knn,iforest",
        "regime=structural", "scale=smoke", f"paths.outputs={tmp_path}",
    ]  # fmt: skip
    subprocess.run(command, cwd=ROOT, check=True, capture_output=True, timeout=600)
    for metric in ("knn", "iforest"):
        job = tmp_path / "runs" / "smoke" / "structural" / metric / "testbed=fetch" / "seed=42"
        result = json.loads((job / "result.json").read_text())
        assert result["status"] == "ok" and result["pool_size"] == 40
        assert 0.0 <= result["success_rate"] <= 1.0 and result["auroc"] is not None
        assert (job / "scores.csv").read_text().count("\n") == 41
    # The recording draws the Fetch scene in 3-D: gripper and block paths and each demo's own goal.
    chunks, _ = read(job / "recording.rrd")
    scores = (job / "scores.csv").read_text().splitlines()[1:]
    demo = scores[0].split(",")[0]
    [goal] = column(chunks[f"demos/{demo}/goal"], "Points3D:positions")
    [path] = column(chunks[f"demos/{demo}/ee"], "LineStrips3D:strips")
    assert np.asarray(path).shape == (60, 3) and np.asarray(goal).size == 3
    assert np.asarray(path)[:, 0].mean() > 1.0  # in the Fetch world's frame (the table at x ~ 1.3 m)
    assert "scene/goal" not in chunks and "scene/table" in chunks  # goals are per demo on Fetch


def test_building_the_env_prints_no_third_party_notice() -> None:
    """gymnasium-robotics prints a notice about its Adroit envs on import: the testbed keeps it out."""
    probe = "from study.testbed.fetch.env import fetch_env; fetch_env('FetchPickAndPlace-v4')"
    command = [sys.executable, "-c", probe]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "Adroit" not in done.stderr and "gymnasium-robotics" not in done.stderr
