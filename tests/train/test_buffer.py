"""The replay buffer: capacity, what is kept, sampling ratios, and the resume round trip."""

from __future__ import annotations

import pytest
import torch

from lerobot_awac.train.buffer import ReplayBuffer, Transitions


def transitions(start: int, n: int) -> Transitions:
    """Rows whose state[0] is their id, so tests can see which rows are stored."""
    ids = torch.arange(start, start + n, dtype=torch.float32)
    return Transitions(
        state=ids[:, None].repeat(1, 3),
        action=torch.zeros(n, 2),
        reward=ids,
        next_state=ids[:, None].repeat(1, 3) + 1,
        terminal=torch.zeros(n, dtype=torch.bool),
        truncated=torch.zeros(n, dtype=torch.bool),
        critic_mask=torch.ones(n, dtype=torch.bool),
    )


def stored_ids(buffer: ReplayBuffer) -> set[int]:
    return {int(x) for x in buffer.storage.state[: len(buffer), 0]}


def test_offline_rows_are_kept_while_online_rows_cycle():
    buffer = ReplayBuffer(capacity=10, state_dim=3, action_dim=2)
    buffer.add_offline(transitions(0, 4))
    buffer.add(transitions(100, 9))  # the ring holds 6: the 3 oldest online rows are gone
    assert len(buffer) == 10 and buffer.num_online == 6
    assert stored_ids(buffer) == {0, 1, 2, 3} | set(range(103, 109))


def test_without_keep_offline_online_data_replaces_the_dataset_oldest_first():
    buffer = ReplayBuffer(capacity=6, state_dim=3, action_dim=2, keep_offline=False)
    buffer.add_offline(transitions(0, 4))
    buffer.add(transitions(100, 3))
    assert stored_ids(buffer) == {1, 2, 3, 100, 101, 102}


def test_a_dataset_larger_than_the_buffer_is_refused():
    buffer = ReplayBuffer(capacity=3, state_dim=3, action_dim=2)
    with pytest.raises(ValueError, match="raise --buffer_capacity"):
        buffer.add_offline(transitions(0, 4))


def test_online_ratio_fixes_the_share_of_online_rows():
    buffer = ReplayBuffer(capacity=1000, state_dim=3, action_dim=2)
    buffer.add_offline(transitions(0, 900))
    buffer.add(transitions(10_000, 10))
    batch = buffer.sample(200, online_ratio=0.25, generator=torch.Generator().manual_seed(0))
    assert int((batch.state[:, 0] >= 10_000).sum()) == 50
    uniform = buffer.sample(2000, generator=torch.Generator().manual_seed(0))
    assert int((uniform.state[:, 0] >= 10_000).sum()) < 100  # ~1 % of the rows are online


def test_online_state_round_trip_restores_the_same_rows_in_the_same_places():
    buffer = ReplayBuffer(capacity=10, state_dim=3, action_dim=2)
    buffer.add_offline(transitions(0, 4))
    buffer.add(transitions(100, 9))
    restored = ReplayBuffer(capacity=10, state_dim=3, action_dim=2)
    restored.add_offline(transitions(0, 4))
    restored.load_online_state_dict(buffer.online_state_dict())
    assert torch.equal(restored.storage.state[:10], buffer.storage.state[:10])
    assert restored.online_added == buffer.online_added == 9
    buffer.add(transitions(200, 2))
    restored.add(transitions(200, 2))
    assert torch.equal(restored.storage.state[:10], buffer.storage.state[:10])
