"""Acting in robosuite: online collection into the replay buffer, and deterministic evaluation.

Both read env observations through `StateReader` (env keys → the policy's flat, normalised state) so the policy sees
exactly what it was trained on, and both use LeRobot-style vector envs with SAME_STEP autoreset.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor

from lerobot_awac.policy.modeling_awac import AWACPolicy
from lerobot_awac.train.buffer import Transitions


class StateReader:
    """Raw env/dataset states → normalised policy input, with the same formula as LeRobot's normaliser step.

    `mean`/`std`/`eps` come from the policy's saved preprocessor, so `lerobot-eval` (which runs that preprocessor)
    and this trainer feed the networks identical inputs.
    """

    def __init__(self, state_keys: list[str], features_map: dict[str, str], mean: Tensor, std: Tensor, eps: float):
        env_key_of = {policy_key: env_key for env_key, policy_key in features_map.items()}
        missing = [k for k in state_keys if k not in env_key_of]
        if missing:
            raise ValueError(f"the env does not produce the policy inputs {missing} (it maps {features_map})")
        self.env_keys = [env_key_of[k] for k in state_keys]
        self.mean, self.denominator = mean.float(), std.float() + eps

    def flat(self, obs: dict[str, np.ndarray]) -> Tensor:
        """Batched env observation dict → (N, S) raw state in the policy's key order."""
        return torch.from_numpy(np.concatenate([np.asarray(obs[k], dtype=np.float32) for k in self.env_keys], -1))

    def normalise(self, state: Tensor) -> Tensor:
        return (state - self.mean) / self.denominator


def _final_obs(info: dict[str, Any], obs: dict[str, np.ndarray], ended: np.ndarray) -> dict[str, np.ndarray]:
    """Under SAME_STEP autoreset an ended env already returns its next episode's first obs; s' is in `final_obs`."""
    if not ended.any():
        return obs
    final = {k: np.array(v, copy=True) for k, v in obs.items()}
    for i in np.flatnonzero(ended):
        for k in final:
            final[k][i] = info["final_obs"][i][k]
    return final


def _success(info: dict[str, Any], ended: np.ndarray) -> np.ndarray:
    """Per-env is_success of this step, from `final_info` for envs whose episode just ended."""
    success = np.asarray(info.get("is_success", np.zeros(len(ended), dtype=bool)), dtype=bool).copy()
    final_info = info.get("final_info")
    if final_info is not None and ended.any():
        success[ended] = np.asarray(final_info["is_success"], dtype=bool)[ended]
    return success


@dataclass
class EpisodeStats:
    """Returns and successes of finished episodes (for logs and curves)."""

    returns: list[float] = field(default_factory=list)
    successes: list[bool] = field(default_factory=list)
    lengths: list[int] = field(default_factory=list)


class Collector:
    """Steps `num_envs` envs with the exploration policy; env workers run while the learner updates."""

    def __init__(self, envs: gym.vector.VectorEnv, reader: StateReader, seed: int):
        self.envs, self.reader = envs, reader
        self.is_async = isinstance(envs, gym.vector.AsyncVectorEnv)
        self.obs, _ = envs.reset(seed=[seed + i for i in range(envs.num_envs)])
        self.ep_return = np.zeros(envs.num_envs)
        self.ep_success = np.zeros(envs.num_envs, dtype=bool)
        self.ep_length = np.zeros(envs.num_envs, dtype=int)
        self.finished = EpisodeStats()

    def step(self, act: Callable[[Tensor], Tensor], while_stepping: Callable[[], None]) -> Transitions:
        """Act once in every env; run `while_stepping` (the gradient updates) while async workers simulate."""
        state = self.reader.flat(self.obs)
        action = act(state).clamp(-1.0, 1.0)
        if self.is_async:
            self.envs.step_async(action.numpy())
            while_stepping()
            next_obs, reward, terminated, truncated, info = self.envs.step_wait()
        else:
            while_stepping()
            next_obs, reward, terminated, truncated, info = self.envs.step(action.numpy())
        ended = np.logical_or(terminated, truncated)
        next_state = self.reader.flat(_final_obs(info, next_obs, ended))
        self._track(reward, _success(info, ended), ended)
        self.obs = next_obs
        return Transitions(
            state=state,
            action=action,
            reward=torch.as_tensor(reward, dtype=torch.float32),
            next_state=next_state,
            terminal=torch.as_tensor(terminated, dtype=torch.bool),
            truncated=torch.as_tensor(truncated, dtype=torch.bool),
            critic_mask=torch.ones(len(reward), dtype=torch.bool),  # online, s' is always observed
        )

    def _track(self, reward: np.ndarray, success: np.ndarray, ended: np.ndarray) -> None:
        self.ep_return += reward
        self.ep_success |= success
        self.ep_length += 1
        for i in np.flatnonzero(ended):
            self.finished.returns.append(float(self.ep_return[i]))
            self.finished.successes.append(bool(self.ep_success[i]))
            self.finished.lengths.append(int(self.ep_length[i]))
            self.ep_return[i], self.ep_success[i], self.ep_length[i] = 0.0, False, 0


@torch.no_grad()
def evaluate(
    policy: AWACPolicy,
    envs: gym.vector.VectorEnv,
    reader: StateReader,
    n_episodes: int,
    seed: int,
) -> dict[str, Any]:
    """`n_episodes` episodes with the deterministic (mean) action, seeds `seed, seed+1, …`; lerobot-eval's format.

    Episodes run in waves of `num_envs`, each env reset with its own seed, so results do not depend on worker count.
    """
    was_training = policy.training
    policy.eval()
    start = time.perf_counter()
    per_episode: list[dict[str, Any]] = []
    n = envs.num_envs
    for wave_start in range(0, n_episodes, n):
        seeds = [seed + wave_start + i for i in range(n)]
        obs, _ = envs.reset(seed=seeds)
        active = np.arange(n) < min(n, n_episodes - wave_start)
        ret, success, length = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=int)
        while active.any():
            action = policy.act(reader.normalise(reader.flat(obs)))
            obs, reward, terminated, truncated, info = envs.step(action.numpy())
            ended = np.logical_or(terminated, truncated)
            ret += reward * active
            success |= _success(info, ended) & active
            length += active
            active &= ~ended
        per_episode += [
            {
                "episode_ix": wave_start + i,
                "sum_reward": float(ret[i]),
                "success": bool(success[i]),
                "length": int(length[i]),
                "seed": seeds[i],
            }
            for i in range(min(n, n_episodes - wave_start))
        ]
    policy.train(was_training)
    elapsed = time.perf_counter() - start
    successes = [e["success"] for e in per_episode]
    return {
        "overall": {
            "pc_success": 100.0 * float(np.mean(successes)),
            "avg_sum_reward": float(np.mean([e["sum_reward"] for e in per_episode])),
            "avg_length": float(np.mean([e["length"] for e in per_episode])),
            "n_episodes": len(per_episode),
            "eval_s": elapsed,
        },
        "per_episode": per_episode,
    }
