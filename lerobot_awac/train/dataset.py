"""Bulk loading of a LeRobotDataset into transitions: whole columns at once, not one `__getitem__` per sample.

Reading the Arrow columns of a small dataset takes a fraction of a second, where stock `lerobot-train`'s per-sample
path reads ~600–1000 samples/s here. Episode boundaries come from `episode_index`: s' is the next frame of the same
episode; at an episode's last frame s' is unknown, so that transition bootstraps only if it is a true termination.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch
from lerobot.datasets.lerobot_dataset import LeRobotDataset
from lerobot.utils.constants import ACTION, DONE, REWARD

from lerobot_awac.policy.checks import HOW_TO_GET_REWARDS
from lerobot_awac.train.buffer import Transitions

logger = logging.getLogger(__name__)


def open_dataset(repo_id: str, root: str | Path | None, episodes: list[int] | None = None) -> LeRobotDataset:
    """Open a local LeRobotDataset with a clear error when it is not there (the Hub is not an option offline)."""
    if root is not None and not (Path(root) / "meta" / "info.json").exists():
        raise FileNotFoundError(
            f"no LeRobotDataset at --dataset.root={root} (meta/info.json is missing). Record one with "
            f"`lerobot-awac collect --dataset.repo_id={repo_id} --dataset.root={root} ...`."
        )
    # The trainer reads low-dim columns only; naming the decoder skips LeRobot's torchcodec probe, which prints a
    # long traceback on machines without FFmpeg libraries.
    return LeRobotDataset(repo_id, root=root, episodes=episodes, video_backend="pyav")


def _column(table: pa.Table, key: str) -> np.ndarray:
    col = table.column(key).combine_chunks()
    if pa.types.is_list(col.type) or pa.types.is_fixed_size_list(col.type) or pa.types.is_large_list(col.type):
        return col.flatten().to_numpy(zero_copy_only=False).reshape(len(col), -1)
    return col.to_numpy(zero_copy_only=False)


def load_transitions(dataset: LeRobotDataset, state_keys: list[str]) -> Transitions:
    """All (s, a, r, s', terminal, truncated) of `dataset`, states as the concatenation of `state_keys`."""
    for key in (REWARD, DONE):
        if key not in dataset.meta.features:
            raise ValueError(f"dataset {dataset.repo_id!r} has no '{key}' feature. {HOW_TO_GET_REWARDS}")
    hf = dataset.hf_dataset
    if getattr(hf, "_indices", None) is not None:  # an episode selection is an index mapping over the full table
        hf = hf.flatten_indices()
    table = hf.data.table if hasattr(hf.data, "table") else hf.data
    order = np.argsort(_column(table, "index"), kind="stable")
    episode = _column(table, "episode_index")[order]
    frame = _column(table, "frame_index")[order]
    state = np.concatenate([_column(table, k)[order].astype(np.float32) for k in state_keys], axis=1)
    action = _column(table, ACTION)[order].astype(np.float32)
    reward = _column(table, REWARD)[order].astype(np.float32).reshape(-1)
    terminal = _column(table, DONE)[order].astype(bool).reshape(-1)

    same_episode_next = np.zeros(len(state), dtype=bool)
    same_episode_next[:-1] = (episode[1:] == episode[:-1]) & (frame[1:] == frame[:-1] + 1)
    next_state = state.copy()
    next_state[:-1][same_episode_next[:-1]] = state[1:][same_episode_next[:-1]]
    last_frame = ~same_episode_next
    if (terminal & ~last_frame).any():
        bad = sorted(set(episode[terminal & ~last_frame].tolist()))
        raise ValueError(
            f"dataset {dataset.repo_id!r}: 'next.done' is True before the end of episode(s) {bad[:10]}; an episode "
            "must end at its termination. Re-record those episodes."
        )
    for name, values in (("observation", state), ("action", action), ("next.reward", reward)):
        finite = np.isfinite(values.reshape(len(values), -1)).all(axis=1)
        if not finite.all():
            bad = sorted(set(episode[~finite].tolist()))
            raise ValueError(
                f"dataset {dataset.repo_id!r}: non-finite values in '{name}' in episode(s) {bad[:10]}. Drop them with "
                "lerobot.datasets.dataset_tools.delete_episodes or re-record."
            )
    truncated = last_frame & ~terminal
    logger.info(
        "loaded %d transitions from %d episodes of %s (%d terminal, %d time-limit ends)",
        len(state),
        len(np.unique(episode)),
        dataset.repo_id,
        int(terminal.sum()),
        int(truncated.sum()),
    )
    return Transitions(
        state=torch.from_numpy(state),
        action=torch.from_numpy(action),
        reward=torch.from_numpy(reward),
        next_state=torch.from_numpy(next_state),
        terminal=torch.from_numpy(terminal),
        truncated=torch.from_numpy(truncated),
        critic_mask=torch.from_numpy(same_episode_next | terminal),
    )
