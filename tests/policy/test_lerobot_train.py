"""Stock `lerobot-train --policy.type=awac` end to end (subprocess, offline), reload and resume."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from lerobot.policies.factory import make_pre_post_processors
from safetensors import safe_open

from lerobot_awac.policy.modeling_awac import AWACPolicy
from tests.policy.synthetic import write_dataset

pytestmark = pytest.mark.slow
LEROBOT_TRAIN = str(Path(sys.executable).parent / "lerobot-train")


def lerobot_train(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "WANDB_MODE": "disabled"}
    return subprocess.run([LEROBOT_TRAIN, *args], capture_output=True, text=True, env=env, timeout=600)


def fresh_run(root, out, steps: int, *extra: str) -> subprocess.CompletedProcess:
    """`lerobot-train --policy.type=awac` on the dataset at `root`, offline, batch 8."""
    return lerobot_train(
        "--policy.type=awac",
        "--policy.device=cpu",
        "--dataset.repo_id=local/tiny",
        f"--dataset.root={root}",
        "--batch_size=8",
        f"--steps={steps}",
        f"--output_dir={out}",
        "--num_workers=0",
        *extra,
    )


def test_lerobot_train_reload_and_resume(tmp_path):
    write_dataset(tmp_path / "ds")
    out = tmp_path / "out"
    common = ["--log_freq=1", "--save_freq=4"]
    run = fresh_run(tmp_path / "ds", out, 4, *common)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "loss_critic" in run.stdout + run.stderr  # the policy's stats are logged

    ckpt = out / "checkpoints" / "last" / "pretrained_model"
    policy = AWACPolicy.from_pretrained(ckpt)
    assert int(policy.num_updates) == 4  # update() (Polyak) ran after each optimizer step
    pre, post = make_pre_post_processors(policy.config, pretrained_path=ckpt)
    obs = {"observation.state": torch.randn(4), "observation.environment_state": torch.randn(3), "task": "synthetic"}
    action = post(policy.select_action(pre(obs)))
    assert action.shape == (1, 2)
    assert torch.isfinite(action).all() and action.abs().max() <= 1.0

    resumed = lerobot_train(
        f"--config_path={ckpt / 'train_config.json'}", "--resume=true", "--steps=8", "--num_workers=0", *common
    )
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    step = json.loads((out / "checkpoints" / "last" / "training_state" / "training_step.json").read_text())["step"]
    assert step == 8
    with safe_open(out / "checkpoints" / "000008" / "pretrained_model" / "model.safetensors", "pt") as f:
        assert int(f.get_tensor("num_updates")) == 8


def test_lerobot_train_refuses_a_dataset_without_rewards(tmp_path):
    write_dataset(tmp_path / "ds", with_reward=False)
    run = fresh_run(tmp_path / "ds", tmp_path / "out", 2)
    assert run.returncode != 0
    assert "has no 'next.reward' feature" in run.stderr
    assert not (tmp_path / "out" / "checkpoints").exists()
