"""Bulk loading of a real recorded Lift dataset: (s, s') pairs, terminations and time limits."""

from __future__ import annotations

import torch
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from lerobot_awac.train.dataset import load_transitions
from tests.train.conftest import REPO_ID

KEYS = ["observation.environment_state", "observation.state"]


def test_state_pairs_match_consecutive_frames_of_the_dataset(lift_dataset):
    ds = LeRobotDataset(REPO_ID, root=lift_dataset)
    t = load_transitions(ds, KEYS)
    assert len(t) == ds.meta.total_frames
    frames = [ds[i] for i in range(len(ds))]
    for i, frame in enumerate(frames):
        state = torch.cat([frame[k] for k in KEYS])
        assert torch.equal(t.state[i], state)
        assert torch.equal(t.action[i], frame["action"])
        assert t.reward[i].item() == frame["next.reward"].item()
        last = i + 1 == len(frames) or frames[i + 1]["episode_index"] != frame["episode_index"]
        if not last:
            assert torch.equal(t.next_state[i], torch.cat([frames[i + 1][k] for k in KEYS]))
        assert bool(t.critic_mask[i]) == (not last or bool(frame["next.done"]))


def test_timeouts_are_stored_as_non_terminal(lift_dataset):
    ds = LeRobotDataset(REPO_ID, root=lift_dataset)
    t = load_transitions(ds, KEYS)
    episode = ds.hf_dataset["episode_index"]
    last = torch.tensor([i + 1 == len(episode) or episode[i + 1] != episode[i] for i in range(len(episode))])
    timed_out = last & ~t.terminal
    assert timed_out.any(), "the fixture must contain an episode cut by its horizon"
    assert t.truncated[timed_out].all() and not t.terminal[timed_out].any()
    assert not t.critic_mask[timed_out].any()  # its s' is unknown: left out of the critic loss, not terminal
    assert t.terminal.sum() == t.reward[last].gt(0).sum()  # each success is a true termination with reward 1
    assert not t.terminal[~last].any()
