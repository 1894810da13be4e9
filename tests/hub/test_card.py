"""The model card states only what the checkpoint's files recorded; its numbers equal the evaluation file's."""

from __future__ import annotations

import json

import pytest

from lerobot_awac.hub.card import format_seeds
from lerobot_awac.hub.errors import HubError
from tests.hub.helpers import awac_eval_info, card_tables, export, make_run, stock_eval_info


def _card(out) -> str:
    return (out / "README.md").read_text()


def test_card_numbers_equal_the_eval_file(run_dir, tmp_path):
    info = json.loads((run_dir / "checkpoints" / "last" / "eval_info.json").read_text())
    rows = card_tables(_card(export(run_dir, tmp_path / "export")))["Evaluation"]
    successes = [ep["success"] for ep in info["per_episode"]]
    seeds = [ep["seed"] for ep in info["per_episode"]]
    n = info["overall"]["n_episodes"]
    assert rows["success rate"] == f"{info['overall']['pc_success']:.1f}% ({sum(successes)} / {n} episodes)"
    assert rows["success rate"] == "60.0% (3 / 5 episodes)"
    assert rows["episodes"] == str(n) == "5"
    assert rows["seeds"] == f"{seeds[0]}–{seeds[-1]}" == "1000–1004"
    assert rows["average return (sum of rewards)"] == f"{info['overall']['avg_sum_reward']:.3f}"
    assert rows["training step evaluated"] == str(info["step"])
    assert rows["env steps at evaluation"] == str(info["env_steps"])
    assert rows["training phase"] == info["phase"]
    assert rows["environment"] == "robosuite Lift (Panda)"


def test_card_reports_a_stock_lerobot_eval_file_without_inventing_seeds(run_dir, tmp_path):
    eval_file = tmp_path / "eval_info.json"
    eval_file.write_text(json.dumps(stock_eval_info((True, False, False))))
    card = _card(export(run_dir, tmp_path / "export", eval_info=str(eval_file)))
    rows = card_tables(card)["Evaluation"]
    assert rows["success rate"] == "33.3% (1 / 3 episodes)"
    assert rows["episodes"] == "3"
    assert "seeds" not in rows and "training step evaluated" not in rows
    assert "Measured by lerobot-eval" in card


def test_card_describes_task_dataset_training_and_curve(run_dir, tmp_path):
    card = _card(export(run_dir, tmp_path / "export"))
    tables = card_tables(card)
    assert card.splitlines()[0] == "---" and "# AWAC policy for robosuite Lift (Panda)" in card
    task, data, training, model = tables["Task"], tables["Training data"], tables["Training"], tables["Model"]
    assert (task["task"], task["robot"], task["environment"]) == ("Lift", "Panda", "robosuite")
    assert task["task description (dataset)"] == '"lift the red cube"'
    assert (data["dataset"], data["episodes"], data["frames"], data["fps"]) == ("`local/lift_demos`", "3", "15", "20")
    assert data["episode sources"] == "expert: 2 (2 successful), noisy: 1 (0 successful)"
    assert training["temperature λ (w = exp(A/λ))"] == "0.3"
    assert (training["batch size"], training["offline updates"], training["seed"]) == ("256", "40", "7")
    assert model["checkpoint step"] == "40" and model["AWAC updates (`num_updates`)"] == "3"
    assert model["weights"].startswith("actor and critic head")
    assert "![Learning curve](learning_curve.png)" in card
    assert 'AWACPolicy.from_pretrained("path/to/this/folder")' in card


def test_card_names_the_repo_it_will_be_pushed_to(run_dir, tmp_path):
    card = _card(export(run_dir, tmp_path / "export", repo_id="user/awac_lift"))
    assert 'AWACPolicy.from_pretrained("user/awac_lift")' in card
    assert "lerobot-eval --policy.path=user/awac_lift --env.type=robosuite --env.task=Lift --env.robots=Panda" in card


def test_unknown_facts_are_left_out(tmp_path):
    run = make_run(tmp_path / "run", curve=False)  # no eval file, no curve, dataset not on this machine
    (run / "checkpoints" / "last" / "pretrained_model" / "train_config.json").unlink()
    card = _card(export(run, tmp_path / "export"))
    for absent in ("## Evaluation", "success rate", "## Learning curve", "## Training data", "## Task", "batch size"):
        assert absent not in card, absent
    assert "# AWAC policy\n" in card and "`observation.state` (9,)" in card


def test_dataset_that_is_not_local_is_named_without_statistics(tmp_path):
    card = _card(export(make_run(tmp_path / "run", dataset_root=tmp_path / "missing"), tmp_path / "export"))
    rows = card_tables(card)["Training data"]
    assert rows["dataset"] == "`local/lift_demos`" and "frames" not in rows and "episode sources" not in rows
    assert "## Evaluation" not in card


def test_eval_file_of_another_step_is_refused(tmp_path):
    run = make_run(tmp_path / "run", eval_info=awac_eval_info(step=99))
    with pytest.raises(HubError, match="evaluates step 99, but the checkpoint is step 40"):
        export(run, tmp_path / "export")


def test_eval_file_without_results_is_refused(run_dir, tmp_path):
    eval_file = tmp_path / "eval_info.json"
    eval_file.write_text(json.dumps({"overall": {"n_episodes": 0}}))
    with pytest.raises(HubError, match="no overall.pc_success"):
        export(run_dir, tmp_path / "export", eval_info=str(eval_file))
    with pytest.raises(HubError, match="does not exist"):
        export(run_dir, tmp_path / "export", eval_info=str(tmp_path / "missing.json"))


def test_seeds_are_a_range_only_when_consecutive():
    assert format_seeds([1000, 1001, 1002]) == "1000–1002"
    assert format_seeds([3, 1, 2]) == "3, 1, 2"
    assert format_seeds([5, 6]) == "5, 6"
