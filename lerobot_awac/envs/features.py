"""The observation/action layout shared by the env, the dataset writers and the policy.

This module is the single source of truth for what `observation.state` and `observation.environment_state` contain,
so that data recorded by the scripted experts, converted robomimic files and live env observations line up element by
element. It does not import robosuite (writers and configs stay light); `tests/envs` checks it against the real scenes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_IMAGES, OBS_STATE

FPS = 20  # robosuite control frequency = dataset fps
ACTION_DIM = 7  # OSC_POSE: dx dy dz (position), ax ay az (axis-angle), gripper; all in [-1, 1]
ACTION_NAMES = ("dx", "dy", "dz", "ax", "ay", "az", "gripper")
DEFAULT_CAMERA_SIZE = 84

# Raw gymnasium observation keys; LeRobot's `preprocess_observation` maps them to the dataset keys.
RAW_STATE_KEY = "agent_pos"
RAW_ENV_STATE_KEY = "environment_state"
RAW_PIXELS_KEY = "pixels"

REWARD = "next.reward"
DONE = "next.done"
SUCCESS = "next.success"


@dataclass(frozen=True)
class TaskSpec:
    """What the env and the writers need to know about one robosuite task."""

    robosuite_name: str  # name for `robosuite.make`
    horizon: int  # default episode length in control steps (20 Hz)
    description: str  # `task_description`, also the dataset's task string
    env_state_fields: tuple[tuple[str, int], ...]  # robosuite `object` observables in `object-state` order

    @property
    def env_state_dim(self) -> int:
        return sum(size for _, size in self.env_state_fields)


# Field order = the order robosuite concatenates its `object` observables into `object-state` (checked by the tests).
TASKS: dict[str, TaskSpec] = {
    "Lift": TaskSpec(
        "Lift",
        150,
        "lift the red cube",
        (("cube_pos", 3), ("cube_quat", 4), ("gripper_to_cube_pos", 3)),
    ),
    "PickPlaceCan": TaskSpec(
        "PickPlaceCan",
        300,
        "pick up the can and place it in its bin",
        (("Can_to_robot0_eef_pos", 3), ("Can_to_robot0_eef_quat", 4), ("Can_pos", 3), ("Can_quat", 4)),
    ),
    "Door": TaskSpec(
        "Door",
        200,
        "open the door",
        (
            ("door_pos", 3),
            ("handle_pos", 3),
            ("hinge_qpos", 1),
            ("door_to_eef_pos", 3),
            ("handle_to_eef_pos", 3),
            ("handle_qpos", 1),
        ),
    ),
    "Stack": TaskSpec(
        "Stack",
        300,
        "stack the red cube on the green cube",
        (
            ("cubeA_pos", 3),
            ("cubeA_quat", 4),
            ("cubeB_pos", 3),
            ("cubeB_quat", 4),
            ("cubeA_to_cubeB", 3),
            ("gripper_to_cubeA", 3),
            ("gripper_to_cubeB", 3),
        ),
    ),
    "NutAssemblySquare": TaskSpec(
        "NutAssemblySquare",
        400,
        "fit the square nut onto the square peg",
        (
            ("SquareNut_to_robot0_eef_pos", 3),
            ("SquareNut_to_robot0_eef_quat", 4),
            ("SquareNut_pos", 3),
            ("SquareNut_quat", 4),
        ),
    ),
}

# Single-arm robots and the number of joint positions of their default gripper (`robot0_gripper_qpos`).
ROBOTS: dict[str, int] = {
    "Panda": 2,  # PandaGripper
    "Sawyer": 2,  # RethinkGripper
    "UR5e": 6,  # Robotiq85Gripper
    "Kinova3": 6,  # Robotiq85Gripper
    "IIWA": 6,  # Robotiq140Gripper
    "Jaco": 6,  # JacoThreeFingerGripper
}

# robosuite observation keys that make up `observation.state` (robomimic's standard low-dim layout).
STATE_FIELDS = ("robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos")


def task_spec(task: str) -> TaskSpec:
    """The spec of `task`, or a ValueError listing the valid names."""
    if task not in TASKS:
        raise ValueError(f"unknown robosuite task {task!r}: choose one of {sorted(TASKS)} (e.g. --env.task=Lift)")
    return TASKS[task]


def gripper_dim(robot: str) -> int:
    """Size of `robot0_gripper_qpos` for `robot`, or a ValueError listing the valid robots."""
    if robot not in ROBOTS:
        raise ValueError(f"unknown robot {robot!r}: choose one of {sorted(ROBOTS)} (e.g. --env.robots=Panda)")
    return ROBOTS[robot]


def state_dim(robot: str) -> int:
    return 3 + 4 + gripper_dim(robot)


def env_state_dim(task: str) -> int:
    return task_spec(task).env_state_dim


def _expand(field: str, size: int) -> list[str]:
    if size == 1:
        return [field]
    if field.endswith("quat"):
        return [f"{field}_{axis}" for axis in "xyzw"]  # robosuite quaternions are xyzw
    if size == 3:
        return [f"{field}_{axis}" for axis in "xyz"]
    return [f"{field}_{i}" for i in range(size)]


def state_names(robot: str) -> list[str]:
    """Per-element names of `observation.state` for `robot`."""
    sizes = (3, 4, gripper_dim(robot))
    return [name for field, size in zip(STATE_FIELDS, sizes, strict=True) for name in _expand(field, size)]


def env_state_names(task: str) -> list[str]:
    """Per-element names of `observation.environment_state` for `task`."""
    return [name for field, size in task_spec(task).env_state_fields for name in _expand(field, size)]


def state_from_raw(raw_obs: Mapping[str, Any]) -> np.ndarray:
    """`observation.state` (float32) from a robosuite (or robomimic) observation dict."""
    missing = [key for key in STATE_FIELDS if key not in raw_obs]
    if missing:
        raise KeyError(f"robosuite observation lacks {missing}: create the env with robot proprioception enabled")
    return np.concatenate([np.asarray(raw_obs[key], dtype=np.float32).reshape(-1) for key in STATE_FIELDS])


def env_state_from_raw(raw_obs: Mapping[str, Any]) -> np.ndarray:
    """`observation.environment_state` (float32): robosuite's `object-state` (robomimic calls it `object`)."""
    for key in ("object-state", "object"):
        if key in raw_obs:
            return np.asarray(raw_obs[key], dtype=np.float32).reshape(-1)
    raise KeyError("robosuite observation lacks 'object-state': create the env with use_object_obs=True")


def dataset_features(
    task: str,
    robot: str = "Panda",
    camera_names: Sequence[str] = (),
    *,
    camera_size: int = DEFAULT_CAMERA_SIZE,
    image_dtype: str = "video",
) -> dict[str, dict[str, Any]]:
    """The LeRobotDataset `features` dict for `task`/`robot` (see docs/ARCHITECTURE.md)."""
    features: dict[str, dict[str, Any]] = {
        OBS_STATE: {"dtype": "float32", "shape": (state_dim(robot),), "names": state_names(robot)},
        OBS_ENV_STATE: {"dtype": "float32", "shape": (env_state_dim(task),), "names": env_state_names(task)},
    }
    for cam in camera_names:
        features[f"{OBS_IMAGES}.{cam}"] = {
            "dtype": image_dtype,
            "shape": (camera_size, camera_size, 3),
            "names": ["height", "width", "channels"],
        }
    features[ACTION] = {"dtype": "float32", "shape": (ACTION_DIM,), "names": list(ACTION_NAMES)}
    features[REWARD] = {"dtype": "float32", "shape": (1,), "names": None}
    features[DONE] = {"dtype": "bool", "shape": (1,), "names": None}
    features[SUCCESS] = {"dtype": "bool", "shape": (1,), "names": None}
    return features


def raw_env_features(
    task: str, robot: str = "Panda", camera_names: Sequence[str] = (), camera_size: int = DEFAULT_CAMERA_SIZE
) -> tuple[dict[str, PolicyFeature], dict[str, str]]:
    """`(features, features_map)` of a LeRobot EnvConfig: raw gym keys -> PolicyFeature, raw key -> dataset key."""
    features = {
        ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(ACTION_DIM,)),
        RAW_STATE_KEY: PolicyFeature(type=FeatureType.STATE, shape=(state_dim(robot),)),
        RAW_ENV_STATE_KEY: PolicyFeature(type=FeatureType.ENV, shape=(env_state_dim(task),)),
    }
    features_map = {ACTION: ACTION, RAW_STATE_KEY: OBS_STATE, RAW_ENV_STATE_KEY: OBS_ENV_STATE}
    for cam in camera_names:
        raw_key = f"{RAW_PIXELS_KEY}/{cam}"
        features[raw_key] = PolicyFeature(type=FeatureType.VISUAL, shape=(camera_size, camera_size, 3))
        features_map[raw_key] = f"{OBS_IMAGES}.{cam}"
    return features, features_map
