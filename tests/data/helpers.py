"""Small builders shared by the data tests: synthetic episodes and robomimic-style HDF5 files."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from lerobot_awac.data.rollout import EpisodeRecord, EpisodeSpec
from lerobot_awac.data.sources import SourceParams
from lerobot_awac.envs.features import env_state_dim, state_dim


def synthetic_record(index: int, length: int, task: str = "Lift", success: bool = True) -> EpisodeRecord:
    """An episode with recognisable values (state[t, 0] = index + t / 1000) and no simulation."""
    rng = np.random.default_rng(index)
    t = np.arange(length)
    state = rng.normal(size=(length, state_dim("Panda"))).astype(np.float32)
    state[:, 0] = index + t / 1000
    successes = np.zeros(length, dtype=bool)
    successes[-1] = success
    return EpisodeRecord(
        spec=EpisodeSpec(index, "expert" if success else "play", asdict(SourceParams()), 10 + index, 20 + index),
        state=state,
        env_state=rng.normal(size=(length, env_state_dim(task))).astype(np.float32),
        action=rng.uniform(-1, 1, size=(length, 7)).astype(np.float32),
        reward=successes.astype(np.float32),
        done=successes.copy(),
        success=successes,
    )


def write_robomimic_hdf5(
    path: Path,
    lengths: tuple[int, ...] = (12, 7, 9),
    env_name: str = "Lift",
    object_dim: int = 10,
    drop: tuple[str, str] | None = None,
    seed: int = 0,
) -> dict[str, dict[str, np.ndarray]]:
    """A file in robomimic's documented low-dim layout; returns what it wrote per demo.

    `drop=("demo_1", "obs/object")` leaves one dataset out, to test the error for missing keys.
    """
    import h5py

    rng = np.random.default_rng(seed)
    written: dict[str, dict[str, np.ndarray]] = {}
    env_args = {
        "env_name": env_name,
        "type": 1,
        "env_version": "1.5.1",
        "env_kwargs": {
            "robots": ["Panda"],
            "reward_shaping": False,
            "control_freq": 20,
            "controller_configs": {"type": "BASIC", "body_parts": {"right": {"type": "OSC_POSE"}}},
        },
    }
    with h5py.File(path, "w") as handle:
        data = handle.create_group("data")
        data.attrs["env_args"] = json.dumps(env_args)
        data.attrs["total"] = int(sum(lengths))
        for i, n in enumerate(lengths):
            name = f"demo_{i}"
            rewards = np.zeros(n)
            rewards[-2:] = 1.0  # success on the last two steps, as robosuite's sparse reward gives
            dones = np.zeros(n, dtype=np.int64)
            dones[-1] = 1
            demo = {
                "actions": rng.uniform(-1, 1, size=(n, 7)),
                "rewards": rewards,
                "dones": dones,
                "obs/robot0_eef_pos": rng.normal(size=(n, 3)),
                "obs/robot0_eef_quat": rng.normal(size=(n, 4)),
                "obs/robot0_gripper_qpos": rng.normal(size=(n, 2)),
                "obs/object": rng.normal(size=(n, object_dim)),
                "obs/robot0_joint_pos": rng.normal(size=(n, 7)),  # extra keys are ignored
            }
            group = data.create_group(name)
            group.attrs["num_samples"] = n
            for key, value in demo.items():
                if drop != (name, key):
                    group.create_dataset(key, data=value)
            written[name] = demo
        handle.create_group("mask").create_dataset("train", data=np.array([b"demo_0", b"demo_2"]))
    return written
