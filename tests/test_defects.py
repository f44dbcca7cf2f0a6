"""Defect injectors, regimes and the contaminated dataset."""

from __future__ import annotations

import hashlib
from collections import Counter

import numpy as np
import pytest

from study.data.defects import DefectParams, RegimeConfig, make_dataset, make_plan, run_expert
from study.data.demos import CLEAN, Dataset
from study.sim.env import SimConfig
from study.testbed import NumpyTestbed

from .conftest import STRUCTURAL, SUBTLE


def _episodes(injector: str, n: int = 100, seed: int = 5):
    config = SimConfig()
    plan, record = make_plan(
        np.array([injector] * n, dtype=object),
        DefectParams(),
        NumpyTestbed(config),
        np.random.default_rng(seed),
    )
    return run_expert(NumpyTestbed(config), np.random.default_rng(seed + 1), plan), record


def _digest(ds: Dataset) -> str:
    h = hashlib.sha256()
    for d in ds.demos:
        h.update(d.demo_id.encode())
        for a in (d.states, d.observations, d.actions):
            h.update(a.tobytes())
    for i in ds.ids:
        h.update(repr(ds.labels[i]).encode())
    return h.hexdigest()


def test_same_seed_same_bytes_other_seed_other_bytes() -> None:
    a = make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 60, seed=11)
    b = make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 60, seed=11)
    c = make_dataset(SUBTLE, DefectParams(), NumpyTestbed(SimConfig()), 60, seed=12)
    assert _digest(a) == _digest(b)
    assert _digest(a) != _digest(c)


def test_subtle_regime_has_equal_shares_at_40_percent(subtle_pool: Dataset) -> None:
    counts = Counter(label.defect for label in subtle_pool.labels.values())
    assert counts == {CLEAN: 120, "action_noise": 20, "tremor": 20, "truncation": 20, "detour": 20}


def test_defect_positions_are_not_their_ids_order(structural_pool: Dataset) -> None:
    clean = structural_pool.labels.is_clean(structural_pool.ids)
    assert 0.2 < clean[:100].mean() < 0.9 and 0.2 < clean[100:].mean() < 0.9


def test_clean_demos_are_successful_expert_episodes(structural_pool: Dataset) -> None:
    config = SimConfig()
    for demo in structural_pool.by_id([i for i in structural_pool.ids if structural_pool.labels[i].is_clean]):
        assert demo.length == config.horizon
        final_obj = demo.states[-1, 7:9]
        assert np.linalg.norm(final_obj - np.asarray(config.goal)) <= config.goal_radius


def test_truncation_cuts_to_about_half_and_changes_nothing_else(subtle_pool: Dataset) -> None:
    lengths = {i: subtle_pool.by_id([i])[0].length for i in subtle_pool.ids}
    for i, label in subtle_pool.labels.items():
        if label.defect == "truncation":
            assert 45 <= lengths[i] <= 55 and label.start == lengths[i]
        else:
            assert lengths[i] == 100


def test_early_release_drops_the_block_midway_and_fails() -> None:
    ep, record = _episodes("early_release")
    assert not ep.success.any()
    config = SimConfig()
    for b in range(len(ep.success)):
        t = ep.release_step[b]
        assert t > 0
        assert ep.actions[b, t:, 6].max() == 0.0  # open from the release on
        assert ep.actions[b, t - 1, 6] == 1.0  # closed just before it
        final = ep.states[b, -1, 7:10]
        start = ep.states[b, 0, 7:9]
        assert final[2] == pytest.approx(config.object_half_height)  # resting on the table
        to_goal = np.linalg.norm(np.asarray(config.goal) - start)
        assert 0.25 * to_goal < np.linalg.norm(final[:2] - start) < 0.9 * to_goal  # partway
        assert np.linalg.norm(final[:2] - np.asarray(config.goal)) > config.goal_radius
        assert abs(record[b]["at_x"] - DefectParams().release_x) <= DefectParams().release_jitter


def test_early_release_is_systematic_in_state_space() -> None:
    ep, _ = _episodes("early_release")
    at_release = ep.states[np.arange(len(ep.success)), ep.release_step]
    params = DefectParams()
    # every defective demo lets go in the same strip of the workspace, carrying, gripper closed
    assert np.all(
        np.abs(at_release[:, 0] - params.release_x) <= params.release_jitter + SimConfig().max_translation
    )
    assert np.all(at_release[:, 6] >= SimConfig().contact_closure) and np.all(at_release[:, 9] > 0.1)  # held


def test_detour_loops_back_then_completes() -> None:
    ep, _ = _episodes("detour")
    assert ep.success.mean() >= 0.95
    goal = np.asarray(SimConfig().goal)
    for b in range(len(ep.success)):
        t = ep.detour_step[b]
        dist = np.linalg.norm(ep.states[b, :, :2] - goal, axis=1)
        assert dist[t + 6] > dist[t] + 0.03  # moved away from the goal for the loop
        np.testing.assert_allclose(ep.actions[b, t : t + 6, :3], -ep.actions[b, t - 6 : t, :3][::-1])


@pytest.mark.parametrize("injector", ["action_noise", "tremor"])
def test_noise_and_tremor_leave_the_task_intact(injector: str) -> None:
    clean, _ = _episodes("clean")
    ep, _ = _episodes(injector)
    assert ep.success.mean() >= 0.9
    jitter = np.abs(np.diff(ep.actions[:, :, :3], 2, axis=1)).mean()
    assert jitter > 1.5 * np.abs(np.diff(clean.actions[:, :, :3], 2, axis=1)).mean()


def test_tremor_is_a_sinusoid_at_the_configured_frequency() -> None:
    clean, _ = _episodes("clean", n=20)
    ep, _ = _episodes("tremor", n=20)
    config, params = SimConfig(), DefectParams()
    residual = ep.actions[:, :, :3] - clean.actions[:, :, :3]
    spectrum = np.abs(np.fft.rfft(residual, axis=1)).sum(axis=(0, 2))
    freqs = np.fft.rfftfreq(config.horizon, config.dt)
    assert abs(freqs[spectrum[1:].argmax() + 1] - params.tremor_hz) <= 0.2


@pytest.mark.parametrize(
    ("build", "key"),
    [
        (lambda: RegimeConfig("x", ["early_release"], contamination=1.5), "regime.contamination"),
        (lambda: RegimeConfig("x", ["wobble"]), "regime.injectors"),
        (lambda: DefectParams(noise_sigma_translation=-1.0), "defects.noise_sigma_translation"),
        (lambda: DefectParams(noise_phi=1.0), "defects.noise_phi"),
        (lambda: make_dataset(STRUCTURAL, DefectParams(), NumpyTestbed(SimConfig()), 0, 1), "pool_size"),
    ],
)
def test_bad_values_are_rejected_naming_the_key(build, key: str) -> None:
    with pytest.raises(ValueError, match=key):
        build()
