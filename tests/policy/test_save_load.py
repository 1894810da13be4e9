"""Save → load round trips: identical actions, and the safetensors file carries actor and critic head."""

from __future__ import annotations

import json

import pytest
import torch
from safetensors import safe_open

from lerobot_awac.policy.modeling_awac import AWACPolicy
from tests.policy.synthetic import awac_config


def _obs(n: int = 6) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(3)
    return {
        "observation.state": torch.randn(n, 4, generator=g),
        "observation.environment_state": torch.randn(n, 3, generator=g),
    }


def _trained_policy() -> AWACPolicy:
    """A policy whose weights differ from any fresh init (a few updates plus a Polyak step)."""
    torch.manual_seed(0)
    policy = AWACPolicy(awac_config(temperature=0.3, weight_mode="softmax"))
    opt = torch.optim.Adam(policy.get_optim_params())
    for _ in range(3):
        loss, _ = policy.compute_loss(
            torch.randn(32, 7), torch.rand(32, 2) * 2 - 1, torch.rand(32), torch.randn(32, 7), torch.zeros(32)
        )
        opt.zero_grad()
        loss.backward()
        opt.step()
        policy.update()
    return policy.eval()


def test_round_trip_gives_identical_actions_and_config(tmp_path):
    policy = _trained_policy()
    policy.save_pretrained(tmp_path)
    loaded = AWACPolicy.from_pretrained(tmp_path)
    assert torch.equal(policy.select_action(_obs()), loaded.select_action(_obs()))
    assert loaded.config.temperature == 0.3 and loaded.config.weight_mode == "softmax"
    assert int(loaded.num_updates) == 3
    for a, b in zip(policy.state_dict().values(), loaded.state_dict().values(), strict=True):
        assert torch.equal(a, b)
    assert json.loads((tmp_path / "config.json").read_text())["type"] == "awac"


def test_safetensors_holds_actor_critic_and_targets(tmp_path):
    _trained_policy().save_pretrained(tmp_path)
    with safe_open(tmp_path / "model.safetensors", framework="pt") as f:
        keys = set(f.keys())
    assert any(k.startswith("actor.") for k in keys)
    assert any(k.startswith("critic.q_networks.") for k in keys)
    assert any(k.startswith("critic.target_q_networks.") for k in keys)
    assert "num_updates" in keys


def test_config_that_disagrees_with_weights_is_refused(tmp_path):
    _trained_policy().save_pretrained(tmp_path)
    cfg = json.loads((tmp_path / "config.json").read_text())
    cfg["actor_hidden_dims"] = [128, 128]
    (tmp_path / "config.json").write_text(json.dumps(cfg))
    with pytest.raises(ValueError, match="config.json describes"):
        AWACPolicy.from_pretrained(tmp_path)


def test_weights_of_another_policy_type_are_refused(tmp_path):
    from safetensors.torch import save_file

    _trained_policy().save_pretrained(tmp_path)
    save_file({"model.layer.weight": torch.zeros(3, 3)}, tmp_path / "model.safetensors")
    with pytest.raises(ValueError, match="Is it an AWAC checkpoint"):
        AWACPolicy.from_pretrained(tmp_path)


def test_constant_state_features_are_not_divided_by_zero():
    import numpy as np

    from lerobot_awac.policy.processor_awac import make_awac_pre_post_processors

    cfg = awac_config(min_state_std=0.01)
    stats = {
        "observation.state": {"mean": np.zeros(4), "std": np.array([1.0, 0.0, 1e-9, 0.5])},
        "observation.environment_state": {"mean": np.zeros(3), "std": np.ones(3)},
    }
    pre, _ = make_awac_pre_post_processors(cfg, stats)
    obs = {"observation.state": torch.full((4,), 0.05), "observation.environment_state": torch.zeros(3), "task": ""}
    out = pre(obs)
    assert torch.allclose(out["observation.state"], torch.tensor([[0.05, 5.0, 5.0, 0.1]]))
    assert stats["observation.state"]["std"][1] == 0.0  # the caller's stats are not modified
