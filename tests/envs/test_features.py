"""The shared observation/dataset layout: names, shapes and dtypes agree with each other (no simulation needed)."""

from __future__ import annotations

import numpy as np
import pytest
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE
from lerobot.utils.feature_utils import dataset_to_policy_features

from lerobot_awac.envs import features as F

EXPECTED_ENV_STATE_DIMS = {"Lift": 10, "PickPlaceCan": 14, "Door": 14, "Stack": 23, "NutAssemblySquare": 14}
EXPECTED_HORIZONS = {"Lift": 150, "PickPlaceCan": 300, "Door": 200, "Stack": 300, "NutAssemblySquare": 400}


def test_tasks_have_the_documented_sizes_and_horizons():
    assert {t: F.env_state_dim(t) for t in F.TASKS} == EXPECTED_ENV_STATE_DIMS
    assert {t: spec.horizon for t, spec in F.TASKS.items()} == EXPECTED_HORIZONS


@pytest.mark.parametrize("task", sorted(F.TASKS))
def test_env_state_names_have_one_name_per_element(task):
    names = F.env_state_names(task)
    assert len(names) == F.env_state_dim(task)
    assert len(set(names)) == len(names)


@pytest.mark.parametrize("robot", sorted(F.ROBOTS))
def test_state_names_have_one_name_per_element(robot):
    names = F.state_names(robot)
    assert len(names) == F.state_dim(robot)
    assert names[:7] == [
        "robot0_eef_pos_x", "robot0_eef_pos_y", "robot0_eef_pos_z",
        "robot0_eef_quat_x", "robot0_eef_quat_y", "robot0_eef_quat_z", "robot0_eef_quat_w",
    ]  # fmt: skip


def test_panda_state_is_robomimics_nine_dims():
    assert F.state_dim("Panda") == 9


def test_dataset_features_have_the_contract_dtypes_and_shapes():
    feats = F.dataset_features("Lift", "Panda", camera_names=("agentview",))
    assert feats[OBS_STATE]["shape"] == (9,) and feats[OBS_STATE]["dtype"] == "float32"
    assert feats[OBS_ENV_STATE]["shape"] == (10,) and feats[OBS_ENV_STATE]["dtype"] == "float32"
    assert feats[ACTION]["shape"] == (7,) and feats[ACTION]["dtype"] == "float32"
    assert feats["next.reward"] == {"dtype": "float32", "shape": (1,), "names": None}
    assert feats["next.done"]["dtype"] == "bool" and feats["next.success"]["dtype"] == "bool"
    assert feats["observation.images.agentview"]["shape"] == (84, 84, 3)
    for key in (OBS_STATE, OBS_ENV_STATE, ACTION):
        assert len(feats[key]["names"]) == feats[key]["shape"][0]


def test_env_features_map_onto_the_dataset_features():
    """What the EnvConfig declares must be what a policy trained on the dataset expects."""
    env_features, features_map = F.raw_env_features("Door", "UR5e", camera_names=("agentview",))
    from_dataset = dataset_to_policy_features(F.dataset_features("Door", "UR5e", camera_names=("agentview",)))
    for raw_key, feature in env_features.items():
        dataset_key = features_map[raw_key]
        assert from_dataset[dataset_key].type == feature.type
        shape = feature.shape if len(feature.shape) == 1 else (feature.shape[2], *feature.shape[:2])  # HWC -> CHW
        assert tuple(from_dataset[dataset_key].shape) == tuple(shape)


def test_state_from_raw_concatenates_in_the_documented_order():
    raw = {"robot0_eef_pos": [1, 2, 3], "robot0_eef_quat": [4, 5, 6, 7], "robot0_gripper_qpos": [8, 9], "x": [0]}
    state = F.state_from_raw(raw)
    assert state.dtype == np.float32
    np.testing.assert_array_equal(state, np.arange(1, 10, dtype=np.float32))


def test_env_state_from_raw_accepts_robomimic_naming():
    np.testing.assert_array_equal(F.env_state_from_raw({"object": np.ones(3)}), np.ones(3, dtype=np.float32))
    with pytest.raises(KeyError, match="use_object_obs"):
        F.env_state_from_raw({"robot0_eef_pos": np.zeros(3)})


def test_unknown_task_lists_the_valid_tasks():
    with pytest.raises(ValueError, match=r"unknown robosuite task 'Lfit'.*Lift.*NutAssemblySquare"):
        F.dataset_features("Lfit", "Panda")


def test_unknown_robot_lists_the_valid_robots():
    with pytest.raises(ValueError, match=r"unknown robot 'Baxter'.*Jaco.*Panda.*UR5e"):
        F.state_names("Baxter")
