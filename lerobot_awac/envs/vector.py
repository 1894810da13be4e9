"""Vectorised robosuite envs, built the way LeRobot builds its own (sync, or async workers in forkserver processes)."""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
from gymnasium.vector import AutoresetMode

from lerobot_awac.envs.robosuite_env import RobosuiteEnv


def make_vector_env(n_envs: int = 1, use_async: bool = False, **env_kwargs: Any) -> gym.vector.VectorEnv:
    """`n_envs` copies of `RobosuiteEnv(**env_kwargs)`.

    Async workers start with `forkserver` so none inherits the parent's MuJoCo/GL state; each creates its robosuite
    scene at its first reset. `SAME_STEP` autoreset puts the finished episode's `is_success` in `info["final_info"]`,
    which is where `lerobot-eval` reads it.
    """
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    RobosuiteEnv(**env_kwargs)  # validate task/robot/options here, not in a worker process
    env_fns = [functools.partial(RobosuiteEnv, **env_kwargs) for _ in range(n_envs)]
    if use_async:  # also for one env: a worker process simulates while the caller computes
        return gym.vector.AsyncVectorEnv(env_fns, context="forkserver", autoreset_mode=AutoresetMode.SAME_STEP)
    return gym.vector.SyncVectorEnv(env_fns, autoreset_mode=AutoresetMode.SAME_STEP)
