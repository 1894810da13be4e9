"""The `robosuite` EnvConfig as LeRobot's stock tools use it: CLI parsing, make_env (sync and async), feature checks."""

from __future__ import annotations

from dataclasses import dataclass

import draccus
import numpy as np
import pytest
import torch
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.envs.factory import make_env
from lerobot.envs.utils import close_envs, env_to_policy_features, preprocess_observation
from lerobot.processor import PolicyProcessorPipeline
from lerobot.utils.feature_utils import dataset_to_policy_features

from lerobot_awac.envs.checks import ObservationShapeCheckStep, check_policy_matches_env
from lerobot_awac.envs.configuration import RobosuiteEnvConfig
from lerobot_awac.envs.features import dataset_features


@dataclass
class _ToolConfig:
    """The shape of lerobot-eval's / lerobot-train's config: an `env` field chosen by `--env.type`."""

    env: EnvConfig | None = None


def test_cli_flags_select_and_configure_the_robosuite_env():
    args = ["--env.type=robosuite", "--env.task=Stack", "--env.robots=UR5e", "--env.horizon=20"]
    cfg = draccus.parse(_ToolConfig, args=args).env
    assert isinstance(cfg, RobosuiteEnvConfig)
    assert (cfg.task, cfg.robots, cfg.horizon, cfg.fps) == ("Stack", "UR5e", 20, 20)
    assert cfg.features["agent_pos"].shape == (13,) and cfg.features["environment_state"].shape == (23,)


def test_unknown_task_in_the_config_lists_the_valid_names():
    with pytest.raises(ValueError, match=r"unknown robosuite task 'Lfit'.*Lift"):
        RobosuiteEnvConfig(task="Lfit")
    with pytest.raises(ValueError, match=r"unknown robot 'panda'.*Panda"):
        RobosuiteEnvConfig(robots="panda")


@pytest.mark.parametrize("cameras", ["", "agentview"])
def test_env_features_equal_the_dataset_features(cameras):
    cfg = RobosuiteEnvConfig(task="PickPlaceCan", robots="Panda", camera_names=cameras)
    from_env = env_to_policy_features(cfg)
    from_dataset = dataset_to_policy_features(
        dataset_features("PickPlaceCan", "Panda", camera_names=[c for c in cameras.split(",") if c])
    )
    assert from_env == from_dataset


@pytest.mark.parametrize("use_async", [False, pytest.param(True, marks=pytest.mark.slow)], ids=["sync", "async"])
def test_make_env_builds_a_vector_env_that_lerobot_eval_can_roll_out(use_async):
    cfg = RobosuiteEnvConfig(task="Lift", horizon=3)
    envs = make_env(cfg, n_envs=2, use_async_envs=use_async)
    vec = envs["robosuite"][0]
    try:
        assert type(vec).__name__ == ("AsyncVectorEnv" if use_async else "SyncVectorEnv")
        obs, _ = vec.reset(seed=[0, 1])
        assert vec.call("_max_episode_steps") == (3, 3)
        assert vec.call("task_description")[0] == "lift the red cube"
        batch = preprocess_observation(obs)
        assert batch["observation.state"].shape == (2, 9)
        assert batch["observation.environment_state"].shape == (2, 10)
        assert not np.allclose(obs["environment_state"][0], obs["environment_state"][1])  # seeds 0 and 1 differ
        for _ in range(3):
            obs, reward, terminated, truncated, info = vec.step(np.zeros((2, 7), dtype=np.float32))
            assert list(info["is_success"]) == [False, False]
        assert list(truncated) == [True, True] and not terminated.any()
        assert list(info["final_info"]["is_success"]) == [False, False]  # where lerobot-eval reads success
        frames = vec.call("render")
        assert frames[0].shape == (cfg.render_size, cfg.render_size, 3)
    finally:
        close_envs(envs)


def _policy_config_for(task: str, robot: str):
    from lerobot_awac.policy.configuration_awac import AWACConfig

    features = dataset_to_policy_features(dataset_features(task, robot))
    return AWACConfig(
        input_features={k: f for k, f in features.items() if f.type is not FeatureType.ACTION},
        output_features={k: f for k, f in features.items() if f.type is FeatureType.ACTION},
    )


def test_policy_matching_the_env_passes_the_check():
    check_policy_matches_env(_policy_config_for("Door", "Kinova3"), RobosuiteEnvConfig(task="Door", robots="Kinova3"))


def test_policy_for_another_robot_fails_naming_both_shapes():
    policy_cfg = _policy_config_for("Lift", "Panda")
    with pytest.raises(ValueError, match=r"'observation.state': policy has shape \(9,\), env robosuite Lift/UR5e has"
                       r" shape \(13,\)"):  # fmt: skip
        check_policy_matches_env(policy_cfg, RobosuiteEnvConfig(task="Lift", robots="UR5e"))


def test_policy_needing_a_camera_the_env_lacks_fails():
    policy_cfg = _policy_config_for("Lift", "Panda")
    policy_cfg.input_features["observation.images.agentview"] = PolicyFeature(FeatureType.VISUAL, (3, 84, 84))
    with pytest.raises(ValueError, match="observation.images.agentview.*does not produce it"):
        check_policy_matches_env(policy_cfg, RobosuiteEnvConfig(task="Lift"))


def test_gym_ids_are_registered_per_task():
    import gymnasium as gym

    env = gym.make("lerobot_awac/robosuite-Door", robots="Jaco", disable_env_checker=True)
    assert (env.unwrapped.task, env.unwrapped.robots) == ("Door", "Jaco")
    assert env.unwrapped.robosuite_env is None  # nothing is simulated before the first reset


def _shape_check_pipeline():
    return PolicyProcessorPipeline(
        steps=[ObservationShapeCheckStep.from_features(_policy_config_for("Lift", "Panda").input_features)]
    )


def test_shape_check_step_passes_batched_and_stacked_observations():
    pipeline = _shape_check_pipeline()
    for batch_shape in ((2,), (2, 2)):
        out = pipeline(
            {
                "observation.state": torch.zeros(*batch_shape, 9),
                "observation.environment_state": torch.zeros(*batch_shape, 10),
            }
        )
        assert out["observation.state"].shape == (*batch_shape, 9)


def test_shape_check_step_names_both_shapes_and_survives_save_and_load(tmp_path):
    _shape_check_pipeline().save_pretrained(tmp_path)
    loaded = PolicyProcessorPipeline.from_pretrained(tmp_path, config_filename="dataprocessorpipeline.json")
    ur5e_obs = {"observation.state": torch.zeros(2, 13), "observation.environment_state": torch.zeros(2, 10)}
    with pytest.raises(ValueError, match=r"'observation.state': the policy expects shape \(9,\) per sample, the "
                       r"observation has \(2, 13\)"):  # fmt: skip
        loaded(ur5e_obs)
