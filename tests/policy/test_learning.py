"""AWAC learns the good action from data where most actions are bad; behaviour cloning of the same data does not."""

from __future__ import annotations

import pytest
import torch

from lerobot_awac.policy.modeling_awac import AWACPolicy
from tests.policy.synthetic import awac_config

N, GOOD_FRACTION = 4000, 0.15


def good_action(state: torch.Tensor) -> torch.Tensor:
    """The rewarded action depends on the state: (0.5·sign(s₀), −0.5)."""
    return torch.stack([0.5 * torch.sign(state[:, 0]), torch.full_like(state[:, 0], -0.5)], dim=-1)


def mixed_quality_data(generator: torch.Generator) -> dict[str, torch.Tensor]:
    """One-step episodes: 15 % good actions (reward 1), 85 % a biased bad habit (reward 0)."""
    state = torch.randn(N, 7, generator=generator)
    good = good_action(state)
    bad = torch.stack([-good[:, 0], torch.full_like(good[:, 1], 0.7)], dim=-1)
    is_good = torch.rand(N, generator=generator) < GOOD_FRACTION
    noise = 0.05 * torch.randn(N, 2, generator=generator)
    action = (torch.where(is_good[:, None], good, bad) + noise).clamp(-1, 1)
    reward = ((action - good).norm(dim=-1) < 0.25).float()
    return {
        "state": state,
        "action": action,
        "reward": reward,
        "next_state": torch.randn(N, 7, generator=generator),
        "terminal": torch.ones(N),
    }


def train(weight_mode: str, steps: int = 500, batch_size: int = 256) -> float:
    """Train on the fixed data and return the mean distance of the policy's action from the good one."""
    torch.manual_seed(0)
    gen = torch.Generator().manual_seed(0)
    data = mixed_quality_data(gen)
    policy = AWACPolicy(awac_config(temperature=0.1, weight_mode=weight_mode, actor_weight_decay=0.0))
    optimizer = torch.optim.Adam(policy.get_optim_params())
    for _ in range(steps):
        idx = torch.randint(0, N, (batch_size,), generator=gen)
        loss, _ = policy.compute_loss(**{k: v[idx] for k, v in data.items()})
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        policy.update()
    test_state = torch.randn(512, 7, generator=gen)
    # The policy reads its inputs in the config's fixed order (sorted keys: environment_state, then state).
    obs = {"observation.environment_state": test_state[:, :3], "observation.state": test_state[:, 3:]}
    action = policy.eval().select_action(obs)
    return (action - good_action(test_state)).norm(dim=-1).mean().item()


@pytest.mark.parametrize("weight_mode", ["clip", "softmax"])
def test_awac_moves_to_the_rewarded_action(weight_mode):
    assert train(weight_mode) < 0.3


def test_behaviour_cloning_of_the_same_data_does_not():
    assert train("uniform") > 0.8
