"""A small real Lift dataset (recorded once per session with `lerobot-awac collect`) for the trainer tests."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent
REPO_ID = "local/lift_trainer_test"


def run_cli(*args: str, timeout: int = 600, check: bool = True) -> subprocess.CompletedProcess:
    env = {**os.environ, "HF_HUB_OFFLINE": "1"}
    proc = subprocess.run([str(BIN / "lerobot-awac"), *args], capture_output=True, text=True, env=env, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"lerobot-awac {args[0]} failed ({proc.returncode}):\n{proc.stderr[-4000:]}")
    return proc


@pytest.fixture(scope="session")
def lift_dataset(tmp_path_factory) -> Path:
    """3 expert + 3 suboptimal episodes, horizon 60 so some episodes end by time limit (not terminal)."""
    root = tmp_path_factory.mktemp("data") / "lift"
    run_cli(
        "collect",
        "--env.task=Lift",
        "--env.horizon=60",
        f"--dataset.repo_id={REPO_ID}",
        f"--dataset.root={root}",
        "--expert_episodes=3",
        "--suboptimal_episodes=3",
        "--suboptimal.sources=[play,hesitant,detour]",
        "--seed=0",
        "--num_workers=1",
    )
    return root


def train_args(dataset: Path, out: Path, **overrides: object) -> list[str]:
    """Tiny budgets: seconds, not minutes."""
    args = {
        "dataset.repo_id": REPO_ID,
        "dataset.root": dataset,
        "env.task": "Lift",
        "env.horizon": 60,
        "offline_steps": 30,
        "online_steps": 40,
        "batch_size": 64,
        "eval_episodes": 2,
        "offline_eval_freq": 15,
        "online_eval_freq": 20,
        "log_freq": 10,
        "output_dir": out,
        "num_envs": 1,
        "async_envs": "false",
    }
    args.update(overrides)
    return ["train", *(f"--{k}={v}" for k, v in args.items())]
