"""Tiny synthetic LeRobotDatasets (written with LeRobot's own writer) and AWAC configs for policy tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from lerobot_awac.policy.configuration_awac import AWACConfig

STATE_DIM, ENV_DIM, ACTION_DIM = 4, 3, 2


def awac_config(state_dim: int = STATE_DIM, env_dim: int = ENV_DIM, action_dim: int = ACTION_DIM, **kw) -> AWACConfig:
    return AWACConfig(
        device="cpu",
        input_features={
            "observation.state": PolicyFeature(FeatureType.STATE, (state_dim,)),
            "observation.environment_state": PolicyFeature(FeatureType.ENV, (env_dim,)),
        },
        output_features={"action": PolicyFeature(FeatureType.ACTION, (action_dim,))},
        **kw,
    )


def write_dataset(
    root: Path,
    repo_id: str = "local/tiny",
    episode_lengths: tuple[int, ...] = (6, 8, 7),
    with_reward: bool = True,
    with_done: bool = True,
    state_dim: int = STATE_DIM,
    nan_in_episode: int | None = None,
) -> LeRobotDataset:
    """Episodes whose state encodes (episode, frame), so tests can check which frames a batch pairs up."""
    features = {
        "observation.state": {"dtype": "float32", "shape": (state_dim,), "names": None},
        "observation.environment_state": {"dtype": "float32", "shape": (ENV_DIM,), "names": None},
        "action": {"dtype": "float32", "shape": (ACTION_DIM,), "names": None},
    }
    if with_reward:
        features["next.reward"] = {"dtype": "float32", "shape": (1,), "names": None}
    if with_done:
        features["next.done"] = {"dtype": "bool", "shape": (1,), "names": None}
    features["next.success"] = {"dtype": "bool", "shape": (1,), "names": None}
    ds = LeRobotDataset.create(repo_id, fps=20, features=features, root=root, use_videos=False)
    rng = np.random.default_rng(0)
    for ep, length in enumerate(episode_lengths):
        succeeds = ep % 2 == 0  # even episodes end in success (terminal), odd ones hit the horizon
        for t in range(length):
            last = t == length - 1
            state = np.zeros(state_dim, dtype=np.float32)
            state[0], state[1] = ep, t
            state[2:] = rng.normal(size=state_dim - 2)
            if nan_in_episode == ep and t == 2:
                state[3] = np.nan
            frame = {
                "observation.state": state,
                "observation.environment_state": rng.normal(size=ENV_DIM).astype(np.float32),
                "action": rng.uniform(-1, 1, size=ACTION_DIM).astype(np.float32),
                "next.success": np.array([succeeds and last]),
                "task": "synthetic task",
            }
            if with_reward:
                frame["next.reward"] = np.array([1.0 if succeeds and last else 0.0], dtype=np.float32)
            if with_done:
                frame["next.done"] = np.array([succeeds and last])
            ds.add_frame(frame)
        ds.save_episode()
    ds.finalize()
    return ds
