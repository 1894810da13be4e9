"""Stock `lerobot-eval` and `lerobot-train --env.type=robosuite` end to end on Lift, with AWAC policies."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from lerobot.configs import FeatureType
from lerobot.envs.utils import env_to_policy_features

from lerobot_awac.envs.checks import ObservationShapeCheckStep
from lerobot_awac.envs.configuration import RobosuiteEnvConfig
from lerobot_awac.envs.features import dataset_features
from lerobot_awac.envs.robosuite_env import RobosuiteEnv

pytestmark = pytest.mark.slow


LEROBOT_ENV = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def _run_tool(name: str, args: list[str], cwd: Path, expect_success: bool = True) -> str:
    cmd = [str(Path(sys.executable).with_name(name)), *args]
    result = subprocess.run(cmd, cwd=cwd, env=LEROBOT_ENV, capture_output=True, text=True, timeout=300)
    output = result.stdout + result.stderr
    assert (result.returncode == 0) == expect_success, output[-4000:]
    return output


def _stats_from_random_rollout(task: str, steps: int = 30) -> dict[str, dict[str, torch.Tensor]]:
    """Normaliser stats of the kind a dataset would give, from random actions in the real scene."""
    env = RobosuiteEnv(task=task)
    try:
        obs, _ = env.reset(seed=0)
        rows = [obs]
        for _ in range(steps):
            obs, *_ = env.step(env.action_space.sample())
            rows.append(obs)
    finally:
        env.close()
    stats = {}
    for raw_key, key in (("agent_pos", "observation.state"), ("environment_state", "observation.environment_state")):
        x = np.stack([row[raw_key] for row in rows])
        stats[key] = {
            "mean": torch.tensor(x.mean(0)),
            "std": torch.tensor(x.std(0) + 1e-3),
            "min": torch.tensor(x.min(0)),
            "max": torch.tensor(x.max(0)),
        }
    return stats


def _save_untrained_awac(path: Path, env_cfg: RobosuiteEnvConfig) -> None:
    from lerobot_awac.policy.configuration_awac import AWACConfig
    from lerobot_awac.policy.modeling_awac import AWACPolicy
    from lerobot_awac.policy.processor_awac import make_awac_pre_post_processors

    features = env_to_policy_features(env_cfg)
    config = AWACConfig(
        input_features={k: f for k, f in features.items() if f.type is not FeatureType.ACTION},
        output_features={k: f for k, f in features.items() if f.type is FeatureType.ACTION},
        actor_hidden_dims=[32, 32],
        critic_hidden_dims=[32, 32],
        device="cpu",
    )
    stats = _stats_from_random_rollout(env_cfg.task)
    policy = AWACPolicy(config, dataset_stats=stats)
    pre, post = make_awac_pre_post_processors(config, dataset_stats=stats)
    if not any(isinstance(step, ObservationShapeCheckStep) for step in pre.steps):
        pre.steps.insert(0, ObservationShapeCheckStep.from_features(config.input_features))
    policy.save_pretrained(path)
    pre.save_pretrained(path)
    post.save_pretrained(path)


def test_stock_lerobot_eval_writes_pc_success_on_lift(tmp_path):
    horizon = 8
    env_cfg = RobosuiteEnvConfig(task="Lift", horizon=horizon)
    policy_dir = tmp_path / "policy"
    _save_untrained_awac(policy_dir, env_cfg)
    out_dir = tmp_path / "eval"
    args = [
        f"--policy.path={policy_dir}",
        "--policy.device=cpu",
        "--env.type=robosuite",
        "--env.task=Lift",
        "--env.robots=Panda",
        f"--env.horizon={horizon}",
        "--env.render_size=64",
        "--eval.n_episodes=2",
        "--eval.batch_size=2",
        "--eval.use_async_envs=true",
        f"--output_dir={out_dir}",
    ]
    _run_tool("lerobot-eval", args, cwd=tmp_path)
    info = json.loads((out_dir / "eval_info.json").read_text())
    overall = info["overall"]
    assert overall["n_episodes"] == 2
    assert 0.0 <= overall["pc_success"] <= 100.0
    assert len(info["per_task"][0]["metrics"]["successes"]) == 2
    assert list((out_dir / "videos").rglob("*.mp4")), "lerobot-eval rendered no video"


def test_stock_lerobot_eval_names_both_shapes_for_a_policy_of_another_robot(tmp_path):
    policy_dir = tmp_path / "policy"
    _save_untrained_awac(policy_dir, RobosuiteEnvConfig(task="Lift", robots="Panda"))
    args = [
        f"--policy.path={policy_dir}",
        "--policy.device=cpu",
        "--env.type=robosuite",
        "--env.task=Lift",
        "--env.robots=UR5e",
        "--env.horizon=2",
        "--eval.n_episodes=1",
        "--eval.batch_size=1",
        f"--output_dir={tmp_path / 'eval'}",
    ]
    output = _run_tool("lerobot-eval", args, cwd=tmp_path, expect_success=False)
    assert "'observation.state': the policy expects shape (9,) per sample, the observation has (1, 13)" in output


def _write_random_lift_dataset(root: Path, episodes: int = 2, steps: int = 10) -> None:
    """A tiny LeRobotDataset with the shared features, recorded from the env (what the data writers produce)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset.create(
        repo_id="local/lift_random", fps=20, features=dataset_features("Lift", "Panda"), root=root, use_videos=False
    )
    env = RobosuiteEnv(task="Lift")
    try:
        for episode in range(episodes):
            obs, _ = env.reset(seed=episode)
            for _ in range(steps):
                action = env.action_space.sample()
                next_obs, reward, terminated, _, info = env.step(action)
                ds.add_frame(
                    {
                        "observation.state": obs["agent_pos"],
                        "observation.environment_state": obs["environment_state"],
                        "action": action,
                        "next.reward": np.array([reward], dtype=np.float32),
                        "next.done": np.array([terminated]),
                        "next.success": np.array([info["is_success"]]),
                        "task": env.task_description,
                    }
                )
                obs = next_obs
            ds.save_episode()
    finally:
        env.close()
        ds.finalize()


def test_lerobot_train_evaluates_the_policy_in_robosuite(tmp_path):
    _write_random_lift_dataset(tmp_path / "dataset")
    out_dir = tmp_path / "train"
    args = [
        "--policy.type=awac",
        "--policy.device=cpu",
        "--policy.actor_hidden_dims=[32,32]",
        "--policy.critic_hidden_dims=[32,32]",
        "--dataset.repo_id=local/lift_random",
        f"--dataset.root={tmp_path / 'dataset'}",
        "--env.type=robosuite",
        "--env.task=Lift",
        "--env.horizon=6",
        "--env.render_size=64",
        "--env_eval_freq=2",
        "--eval.n_episodes=1",
        "--eval.batch_size=1",
        "--steps=2",
        "--batch_size=8",
        "--num_workers=0",
        "--save_freq=2",
        f"--output_dir={out_dir}",
    ]
    _run_tool("lerobot-train", args, cwd=tmp_path)
    assert list((out_dir / "eval").rglob("*.mp4")), "lerobot-train ran no robosuite evaluation"
    assert (out_dir / "checkpoints" / "last" / "pretrained_model" / "config.json").exists()
