"""Presets in configs/ load as AWACTrainConfig, and command-line flags override them (LeRobot's convention)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lerobot_awac.train.config import parse_train_config

ROOT = Path(__file__).parents[2]
BENCHMARK_PLAN = ROOT / "configs" / "benchmark" / "plan.json"
CONFIGS = sorted([*(ROOT / "configs").glob("*.json"), *(ROOT / "configs" / "benchmark").glob("*.json")])
CONFIGS.remove(BENCHMARK_PLAN)


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_every_preset_parses_and_flags_override_it(path):
    cfg = parse_train_config(
        [f"--config_path={path}", "--dataset.root=/nowhere", "--policy.temperature=0.7", "--online_steps=5"]
    )
    assert cfg.policy.temperature == 0.7 and cfg.online_steps == 5
    assert cfg.dataset.root == "/nowhere" and cfg.dataset.repo_id


def test_presets_cover_the_four_tasks():
    tasks = {parse_train_config([f"--config_path={p}"]).env.task for p in CONFIGS}
    assert {"Lift", "PickPlaceCan", "Door", "Stack"} <= tasks


def test_finetune_defaults_to_no_offline_phase_but_a_flag_wins():
    assert parse_train_config(["--dataset.repo_id=x"], defaults={"offline_steps": "0"}).offline_steps == 0
    assert (
        parse_train_config(["--dataset.repo_id=x", "--offline_steps=7"], defaults={"offline_steps": "0"}).offline_steps
        == 7
    )


def test_missing_data_is_a_clear_error():
    with pytest.raises(ValueError, match="lerobot-awac collect"):
        parse_train_config([])


def test_benchmark_plan_names_a_preset_of_each_task_and_its_dataset():
    plan = json.loads(BENCHMARK_PLAN.read_text())
    assert {"Lift", "PickPlaceCan", "Door"} <= set(plan["tasks"])
    for task, spec in plan["tasks"].items():
        cfg = parse_train_config([f"--config_path={ROOT / spec['preset']}"])
        assert cfg.env.task == task and cfg.dataset.repo_id == f"local/{spec['dataset']}"
    assert len(plan["seeds"]) >= 3
    for stage in ("offline_success", "final_success"):  # the targets, for tasks the plan runs
        assert set(plan["targets"][stage]) <= set(plan["tasks"])
        assert all(0 < goal <= 1 for goal in plan["targets"][stage].values())
