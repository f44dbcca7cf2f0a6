"""The three gripper models: what the closure reads while a block is held, and the expert under each."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from study.data.defects import Plan, run_expert
from study.pipeline.config import composed
from study.pipeline.variant import current_variant
from study.sim.env import GRIPPER_MODELS, PickPlaceEnv, SimConfig
from study.testbed import NumpyTestbed


def _hold(gripper: str) -> tuple[PickPlaceEnv, object]:
    """An arm lowered onto a block at the origin and closed on it (command 1)."""
    env = PickPlaceEnv(SimConfig(gripper=gripper))
    state = env.reset(np.array([[0.0, 0.0]]))
    for _ in range(9):  # 20 cm -> 2 cm, the block's centre
        state = env.step(state, np.array([[0, 0, -0.02, 0, 0, 0, 0.0]]))
    for _ in range(4):
        state = env.step(state, np.array([[0, 0, 0, 0, 0, 0, 1.0]]))
    assert state.grasped[0]
    return env, state


def _command(env: PickPlaceEnv, state, value: float, steps: int = 3):
    for _ in range(steps):
        state = env.step(state, np.array([[0, 0, 0.01, 0, 0, 0, value]]))
    return state


@pytest.mark.parametrize("gripper", GRIPPER_MODELS)
def test_the_expert_keeps_99_percent_under_every_gripper_model(gripper: str) -> None:
    env = NumpyTestbed(SimConfig(gripper=gripper))
    episodes = run_expert(env, np.random.default_rng(0), Plan.clean(1000, env.horizon, 7))
    assert episodes.success.mean() >= 0.99


def test_compliant_closure_follows_the_command_through_a_held_block() -> None:
    env, state = _hold("compliant")
    assert state.gripper[0] == 1.0
    state = _command(env, state, 0.85)
    assert state.gripper[0] == pytest.approx(0.85) and state.grasped[0]
    state = _command(env, state, 0.7, steps=1)  # sags below contact: the block slips
    assert not state.grasped[0]


@pytest.mark.parametrize("command", [1.0, 0.9, 0.8])
def test_rigid_fingers_read_the_blocks_width_whatever_the_command_above_contact(command: float) -> None:
    env, state = _hold("rigid")
    cc = env.config.contact_closure
    assert state.gripper[0] == cc
    state = _command(env, state, command)
    assert state.gripper[0] == cc and state.grasped[0]
    state = _command(env, state, 0.5, steps=1)  # opening below contact lets go
    assert not state.grasped[0] and state.gripper[0] == pytest.approx(0.5)


def test_rigid_fingers_that_miss_close_fully() -> None:
    env = PickPlaceEnv(SimConfig(gripper="rigid"))
    state = env.reset(np.array([[0.0, 0.0]]))  # arm 18 cm above the block
    state = _command(env, state, 1.0, steps=4)
    assert state.gripper[0] == 1.0 and not state.grasped[0]


def test_binary_command_sets_a_direction_and_the_fingers_move_at_their_speed_limit() -> None:
    env, state = _hold("binary")
    speed, cc = env.config.gripper_speed, env.config.contact_closure
    assert state.gripper[0] == cc
    state = _command(env, state, 0.51)  # above the threshold: stays closed on the block
    assert state.gripper[0] == cc and state.grasped[0]
    state = _command(env, state, 0.49, steps=1)  # at or below: opens by one full speed step
    assert state.gripper[0] == pytest.approx(cc - speed) and not state.grasped[0]
    executed = env.clip_action(np.array([[0, 0, 0, 0, 0, 0, 0.7], [0, 0, 0, 0, 0, 0, 0.2]]))
    np.testing.assert_array_equal(executed[:, 6], [1.0, 0.0])


def test_an_unknown_gripper_model_is_rejected_with_the_choices() -> None:
    with pytest.raises(ValueError, match="sim.gripper='soft'.*compliant, rigid, binary"):
        SimConfig(gripper="soft")


@pytest.mark.parametrize(
    ("option", "gripper"),
    [("compliant", "compliant"), ("default", "compliant"), ("rigid", "rigid"), ("binary", "binary")],
)
def test_each_conf_sim_option_composes_its_gripper_model(option: str, gripper: str) -> None:
    sim = OmegaConf.to_object(composed([f"sim={option}"]).sim)
    assert sim.gripper == gripper
    assert sim.horizon == SimConfig().horizon  # everything else comes from conf/sim/compliant.yaml


def test_the_old_name_of_the_compliant_gripper_names_the_new_folder() -> None:
    from tests.test_layout import job_folder

    new = job_folder("paths.outputs=/o", "sim=compliant")
    assert (
        new == "runs/paper/subtle/knn/sim=compliant/seed=42" == job_folder("paths.outputs=/o", "sim=default")
    )
    assert current_variant("sim=default,policy=mlp") == "sim=compliant,policy=mlp"
    assert current_variant("defects.truncation_keep=[0.3,0.4]") == "defects.truncation_keep=[0.3,0.4]"


def test_an_option_that_extends_default_names_only_its_choice_in_the_job_folder() -> None:
    from tests.test_layout import job_folder

    assert job_folder("paths.outputs=/o", "sim=binary") == "runs/paper/subtle/knn/sim=binary/seed=42"
    assert job_folder("paths.outputs=/o", "sim=binary", "sim.gripper=binary") == job_folder(
        "paths.outputs=/o", "sim=binary"
    )
    assert job_folder("paths.outputs=/o", "sim=binary", "sim.gripper_threshold=0.4").endswith(
        "sim=binary,sim.gripper_threshold=0.4/seed=42"
    )
