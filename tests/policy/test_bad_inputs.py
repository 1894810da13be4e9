"""Bad data stops training early with an error that names the problem and the fix."""

from __future__ import annotations

import pytest
import torch
from lerobot.datasets.lerobot_dataset import LeRobotDataset
from lerobot.policies.factory import make_policy

from lerobot_awac.policy.configuration_awac import AWACConfig
from lerobot_awac.policy.modeling_awac import AWACPolicy
from tests.policy.synthetic import awac_config, write_dataset


@pytest.mark.parametrize(
    ("missing", "kwargs"), [("next.reward", {"with_reward": False}), ("next.done", {"with_done": False})]
)
def test_dataset_without_rewards_or_terminations_is_refused_before_training(tmp_path, missing, kwargs):
    ds = write_dataset(tmp_path / "ds", **kwargs)
    with pytest.raises(ValueError, match=f"no '{missing}'.*lerobot-awac collect"):
        make_policy(AWACConfig(device="cpu"), ds_meta=ds.meta)


def test_pretrained_policy_on_a_dataset_with_other_shapes_is_refused(tmp_path):
    AWACPolicy(awac_config(state_dim=4)).save_pretrained(tmp_path / "policy")
    ds = write_dataset(tmp_path / "ds", state_dim=6)
    cfg = AWACConfig.from_pretrained(tmp_path / "policy")
    cfg.pretrained_path = tmp_path / "policy"
    with pytest.raises(ValueError, match=r"observation.state.*\(4,\).*\(6,\)"):
        make_policy(cfg, ds_meta=ds.meta)


def test_observation_of_the_wrong_shape_names_both_shapes():
    policy = AWACPolicy(awac_config(state_dim=4)).eval()
    obs = {"observation.state": torch.zeros(2, 9), "observation.environment_state": torch.zeros(2, 3)}
    with pytest.raises(ValueError, match=r"built for shape \(4,\).*provides \(9,\)"):
        policy.select_action(obs)


def _batch(reward: torch.Tensor) -> dict:
    return {
        "observation.state": torch.zeros(3, 2, 4),
        "observation.environment_state": torch.zeros(3, 2, 3),
        "action": torch.zeros(3, 2),
        "next.reward": reward,
        "next.done": torch.zeros(3, dtype=torch.bool),
        "episode_index": torch.tensor([4, 7, 9]),
    }


def test_non_finite_reward_names_the_episode():
    policy = AWACPolicy(awac_config())
    with pytest.raises(ValueError, match=r"Non-finite.*'reward'.*episode\(s\) \[7\]"):
        policy.forward(_batch(torch.tensor([0.0, float("nan"), 1.0])))


def test_non_finite_observation_names_the_episode():
    policy = AWACPolicy(awac_config())
    batch = _batch(torch.zeros(3))
    batch["observation.state"][2, 1, 0] = float("inf")
    with pytest.raises(ValueError, match=r"Non-finite.*'next_state'.*episode\(s\) \[9\]"):
        policy.forward(batch)


def test_batch_without_done_is_not_silently_zero():
    policy = AWACPolicy(awac_config())
    batch = _batch(torch.zeros(3))
    batch["next.done"] = False  # what LeRobot's converter yields for a dataset without the column
    with pytest.raises(KeyError, match="next.done"):
        policy.forward(batch)


def test_lerobot_batches_pair_each_frame_with_the_next_one(tmp_path):
    """Through LeRobot's own reader: s' is frame t+1 of the same episode, padded only at the episode's end."""
    ds = write_dataset(tmp_path / "ds")
    cfg = AWACConfig(device="cpu")
    policy = make_policy(cfg, ds_meta=ds.meta)
    reader = LeRobotDataset(
        "local/tiny",
        root=tmp_path / "ds",
        delta_timestamps={
            k: [i / ds.fps for i in cfg.observation_delta_indices]
            for k in ("observation.state", "observation.environment_state")
        },
    )
    batch = torch.utils.data.default_collate([reader[i] for i in range(len(reader))])
    t = policy.transitions_from_batch(batch)
    # state[:, -4:] is observation.state (sorted order: environment_state, state); its [0], [1] = (episode, frame).
    ep, frame = batch["observation.state"][:, 0, 0], batch["observation.state"][:, 0, 1]
    next_ep, next_frame = batch["observation.state"][:, 1, 0], batch["observation.state"][:, 1, 1]
    last = batch["observation.state_is_pad"][:, 1]
    assert torch.equal(next_ep, ep)
    assert torch.equal(next_frame[~last], frame[~last] + 1)
    # Even episodes end in success (terminal, kept); odd ones are cut by the horizon (not terminal, masked).
    assert torch.equal(t["terminal"].bool(), last & (ep % 2 == 0))
    assert torch.equal(t["critic_mask"].bool(), ~last | (ep % 2 == 0))
