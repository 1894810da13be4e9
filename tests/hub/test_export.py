"""`lerobot-awac export`: the Hub layout, identical actions after loading, atomic writes, checkpoint resolution."""

from __future__ import annotations

import json

import pytest
import torch
from lerobot.policies.factory import make_pre_post_processors
from safetensors import safe_open

from lerobot_awac.hub.checkpoint import resolve_checkpoint
from lerobot_awac.hub.errors import HubError
from lerobot_awac.policy.modeling_awac import AWACPolicy
from tests.hub.helpers import STEP, export, files_of, png_bytes

PROCESSOR_FILES = {
    "policy_preprocessor.json",
    "policy_preprocessor_step_4_normalizer_processor.safetensors",
    "policy_postprocessor.json",
    "policy_postprocessor_step_0_unnormalizer_processor.safetensors",
}


def _raw_observation(n: int = 5) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(11)
    return {
        "observation.state": torch.randn(n, 9, generator=g),
        "observation.environment_state": torch.randn(n, 10, generator=g),
    }


def _act(path) -> torch.Tensor:
    """Raw observation -> preprocessor -> policy -> postprocessor, loaded the way lerobot-eval loads `path`."""
    policy = AWACPolicy.from_pretrained(path)
    pre, post = make_pre_post_processors(policy.config, pretrained_path=str(path))
    return post(policy.select_action(pre(_raw_observation())))


def test_export_then_from_pretrained_gives_identical_actions(run_dir, tmp_path):
    out = export(run_dir, tmp_path / "export")
    assert torch.equal(_act(out), _act(run_dir / "checkpoints" / "last" / "pretrained_model"))


def test_export_folder_holds_exactly_the_hub_layout(run_dir, tmp_path):
    out = export(run_dir, tmp_path / "export")
    expected = {"config.json", "model.safetensors", "train_config.json", "README.md", "learning_curve.png"}
    assert set(files_of(out)) == expected | PROCESSOR_FILES
    config = json.loads((out / "config.json").read_text())
    assert config["type"] == "awac" and config["export_actor_only"] is False
    pretrained = run_dir / "checkpoints" / "last" / "pretrained_model"
    for name in PROCESSOR_FILES | {"model.safetensors", "train_config.json"}:
        assert (out / name).read_bytes() == (pretrained / name).read_bytes(), name
    assert (out / "learning_curve.png").read_bytes() == (run_dir / "curve.png").read_bytes()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "a temporary folder was left behind"


def test_actor_only_export_is_marked_in_config_and_carries_no_critic(run_dir, tmp_path):
    out = export(run_dir, tmp_path / "export", actor_only=True)
    assert json.loads((out / "config.json").read_text())["export_actor_only"] is True
    with safe_open(out / "model.safetensors", framework="pt") as f:
        keys = set(f.keys())
    assert keys and all(k.startswith("actor.") or k == "num_updates" for k in keys)
    assert "actor only" in (out / "README.md").read_text()
    assert torch.equal(_act(out), _act(run_dir / "checkpoints" / "last" / "pretrained_model"))


def test_actor_only_checkpoint_cannot_be_exported_with_a_critic(run_dir, tmp_path):
    actor_only = export(run_dir, tmp_path / "actor", actor_only=True)
    with pytest.raises(HubError, match="actor-only export.*--actor_only=true"):
        export(actor_only, tmp_path / "full")


def test_policy_path_resolves_run_folder_last_and_step_folder(run_dir):
    pretrained = (run_dir / "checkpoints" / f"{STEP:06d}" / "pretrained_model").resolve()
    for path in (run_dir, run_dir / "checkpoints", run_dir / "checkpoints" / "last", pretrained.parent, pretrained):
        ckpt = resolve_checkpoint(path)
        assert ckpt.pretrained_dir == pretrained and ckpt.step == STEP and ckpt.output_dir == run_dir.resolve()


def test_policy_path_without_a_checkpoint_is_an_error(tmp_path):
    (tmp_path / "run" / "checkpoints").mkdir(parents=True)
    with pytest.raises(HubError, match="holds no checkpoint"):
        resolve_checkpoint(tmp_path / "run")
    with pytest.raises(HubError, match="holds no policy"):
        resolve_checkpoint(tmp_path)
    with pytest.raises(HubError, match="does not exist"):
        resolve_checkpoint(tmp_path / "missing")


def test_existing_output_dir_needs_overwrite(run_dir, tmp_path):
    out = export(run_dir, tmp_path / "export")
    with pytest.raises(HubError, match="already exists.*--overwrite=true"):
        export(run_dir, out)
    before = files_of(out)
    (run_dir / "curve.png").write_bytes(png_bytes(3, 3))
    export(run_dir, out, overwrite=True)
    assert files_of(out)["learning_curve.png"] == png_bytes(3, 3) != before["learning_curve.png"]


def test_failed_export_leaves_the_previous_export_untouched(run_dir, tmp_path):
    out = export(run_dir, tmp_path / "export")
    before = files_of(out)
    eval_file = run_dir / "checkpoints" / "last" / "eval_info.json"
    info = json.loads(eval_file.read_text())
    info["overall"]["pc_success"] = 99.0  # contradicts its own per-episode results
    eval_file.write_text(json.dumps(info))
    with pytest.raises(HubError, match="inconsistent"):
        export(run_dir, out, overwrite=True)
    assert files_of(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["export", "run"]


def test_overwrite_never_replaces_a_folder_that_is_not_an_export(run_dir, tmp_path):
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "todo.txt").write_text("keep me")
    with pytest.raises(HubError, match="not a previous export"):
        export(run_dir, tmp_path / "notes", overwrite=True)
    with pytest.raises(HubError, match="holds the checkpoint itself"):
        export(run_dir, run_dir, overwrite=True)
    assert (tmp_path / "notes" / "todo.txt").read_text() == "keep me"
