"""Scripted experts: geometry helpers, and each expert solving its task in the real env."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lerobot_awac.data.experts import EXPERTS, make_expert
from lerobot_awac.data.experts.base import grasp_yaw, orientation_action, rotation_error, top_down_rotation, yaw_of
from lerobot_awac.data.experts.door import DoorGeometry
from lerobot_awac.envs.features import TASKS
from lerobot_awac.envs.robosuite_env import RobosuiteEnv

SEEDS = (0, 1)


def test_top_down_rotation_is_a_rotation_pointing_down():
    rot = top_down_rotation(0.7)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    np.testing.assert_allclose(rot[:, 2], [0, 0, -1])
    assert yaw_of(rot) == pytest.approx(0.7)


def test_grasp_yaw_never_turns_more_than_45_degrees():
    for object_yaw in np.linspace(-math.pi, math.pi, 37):
        quat = [0.0, 0.0, math.sin(object_yaw / 2), math.cos(object_yaw / 2)]  # xyzw about z
        for gripper_yaw in (-2.0, 0.0, 1.0, 3.0):
            chosen = grasp_yaw(np.array(quat), gripper_yaw)
            assert abs(chosen - gripper_yaw) <= math.pi / 4 + 1e-9
            # aligned with a face: differs from the object's yaw by a multiple of 90°
            assert math.remainder(chosen - object_yaw, math.pi / 2) == pytest.approx(
                0.0, abs=1e-6
            )  # quat2mat is float32


def test_orientation_action_points_towards_the_target():
    current, desired = top_down_rotation(0.0), top_down_rotation(0.2)
    action = orientation_action(current, desired)
    np.testing.assert_allclose(action, [0.0, 0.0, 0.4], atol=1e-6)  # 0.2 rad about +z = 0.4 of the 0.5 rad scale
    assert rotation_error(current, desired) == pytest.approx(0.2)


def test_every_task_but_nut_assembly_has_an_expert():
    assert set(EXPERTS) == set(TASKS) - {"NutAssemblySquare"}
    with pytest.raises(ValueError, match="no scripted expert"):
        make_expert("NutAssemblySquare")


def test_door_geometry_reproduces_the_observed_handle():
    env = RobosuiteEnv(task="Door")
    try:
        env.reset(seed=3)
        for _ in range(3):
            obs = env.robosuite_obs
            door = DoorGeometry.from_obs(obs)
            np.testing.assert_allclose(door.handle_at(door.handle_qpos), obs["handle_pos"], atol=1e-6)
            assert door.normal_out[1] > 0.9  # the lever side faces the robot (+y)
            env.step(np.zeros(7))
    finally:
        env.close()


@pytest.mark.parametrize("task", sorted(EXPERTS))
def test_expert_solves_its_task_within_the_default_horizon(task: str):
    env = RobosuiteEnv(task=task)
    expert = make_expert(task)
    try:
        for seed in SEEDS:
            env.reset(seed=seed)
            expert.reset()
            for _ in range(env._max_episode_steps):
                _, reward, terminated, truncated, info = env.step(expert.act(env.robosuite_obs))
                if terminated or truncated:
                    break
            assert terminated and info["is_success"] and reward == 1.0, f"{task} seed {seed}: phase {expert.phase}"
    finally:
        env.close()
