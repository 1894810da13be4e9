"""Stock `lerobot-eval --policy.path=<export>` runs an exported folder in robosuite, and the card reports its file."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.hub.helpers import card_tables, export, make_run

pytestmark = pytest.mark.slow


def test_stock_lerobot_eval_runs_an_actor_only_export_and_the_card_reports_it(tmp_path):
    run = make_run(tmp_path / "run")  # a Lift/Panda policy (state 9, env state 10, action 7), no eval yet
    deployed = export(run, tmp_path / "deploy", actor_only=True)
    eval_dir = tmp_path / "eval"
    args = [
        f"--policy.path={deployed}",
        "--policy.device=cpu",
        "--env.type=robosuite",
        "--env.task=Lift",
        "--env.robots=Panda",
        "--env.horizon=5",
        "--env.render_size=32",
        "--eval.n_episodes=2",
        "--eval.batch_size=1",
        "--eval.use_async_envs=false",
        f"--output_dir={eval_dir}",
    ]
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    cmd = [str(Path(sys.executable).with_name("lerobot-eval")), *args]
    result = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert result.returncode == 0, (result.stdout + result.stderr)[-4000:]
    info = json.loads((eval_dir / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 2

    card = (export(run, tmp_path / "export", eval_info=str(eval_dir / "eval_info.json")) / "README.md").read_text()
    rows = card_tables(card)["Evaluation"]
    successes = info["per_task"][0]["metrics"]["successes"]
    assert rows["success rate"] == f"{info['overall']['pc_success']:.1f}% ({sum(successes)} / 2 episodes)"
    assert rows["episodes"] == "2" and "seeds" not in rows
