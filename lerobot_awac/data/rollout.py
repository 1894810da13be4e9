"""Run one source for one episode in a `RobosuiteEnv` and keep every frame in the dataset's layout.

An episode is fully determined by its `EpisodeSpec` (source, knobs and seeds), which is what makes collection
independent of the number of workers and lets an interrupted run continue exactly where it stopped.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from lerobot_awac.data.sources import SOURCES, SourceParams, make_source
from lerobot_awac.envs.features import RAW_ENV_STATE_KEY, RAW_PIXELS_KEY, RAW_STATE_KEY


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything that decides an episode's content."""

    index: int  # episode_index in the dataset
    source: str
    params: dict[str, Any]  # SourceParams fields (as a dict, so the spec pickles and serialises simply)
    env_seed: int
    source_seed: int

    def source_params(self) -> SourceParams:
        return SourceParams(**self.params)


def episode_seeds(seed: int, index: int) -> tuple[int, int]:
    """(env seed, source seed) of episode `index`: independent streams derived from the run seed."""
    env_state, source_state = np.random.SeedSequence([seed, index]).generate_state(2)
    return int(env_state), int(source_state)


@dataclass
class EpisodeRecord:
    """One recorded episode: frame t holds the observation at t, the action taken and what the step returned."""

    spec: EpisodeSpec
    state: np.ndarray  # (T, state_dim) float32
    env_state: np.ndarray  # (T, env_state_dim) float32
    action: np.ndarray  # (T, 7) float32
    reward: np.ndarray  # (T,) float32
    done: np.ndarray  # (T,) bool: true termination only, never the horizon
    success: np.ndarray  # (T,) bool
    images: dict[str, np.ndarray] = field(default_factory=dict)  # camera -> (T, H, W, 3) uint8
    sim_unstable: bool = False

    @property
    def length(self) -> int:
        return int(len(self.action))

    @property
    def succeeded(self) -> bool:
        return bool(self.success.any())

    def metadata(self) -> dict[str, Any]:
        """The per-episode line of `meta/awac_episodes.jsonl`."""
        return {
            "episode_index": self.spec.index,
            "source": self.spec.source,
            "params": SOURCES[self.spec.source].params_of(self.spec.source_params()),
            "success": self.succeeded,
            "length": self.length,
            "return": float(self.reward.sum()),
            "env_seed": self.spec.env_seed,
            "source_seed": self.spec.source_seed,
            "sim_unstable": self.sim_unstable,
        }


def run_episode(env: Any, spec: EpisodeSpec) -> EpisodeRecord:
    """Roll out `spec.source` in `env` (a RobosuiteEnv) until termination or the horizon."""
    source = make_source(spec.source, env.task, env._max_episode_steps, spec.source_params())
    source.reset(np.random.default_rng(spec.source_seed))
    obs, _ = env.reset(seed=spec.env_seed)
    states, env_states, actions, rewards, dones, successes = [], [], [], [], [], []
    images: dict[str, list[np.ndarray]] = {cam: [] for cam in getattr(env, "camera_names", ())}
    unstable = False
    while True:
        action = source.act(env.robosuite_obs)
        states.append(obs[RAW_STATE_KEY])
        env_states.append(obs[RAW_ENV_STATE_KEY])
        for cam, frames in images.items():
            frames.append(obs[RAW_PIXELS_KEY][cam])
        obs, reward, terminated, truncated, info = env.step(action)
        actions.append(action)
        rewards.append(reward)
        dones.append(terminated)
        successes.append(bool(info["is_success"]))
        if terminated or truncated:
            unstable = bool(info.get("sim_unstable", False))
            break
    return EpisodeRecord(
        spec=spec,
        state=np.asarray(states, dtype=np.float32),
        env_state=np.asarray(env_states, dtype=np.float32),
        action=np.asarray(actions, dtype=np.float32),
        reward=np.asarray(rewards, dtype=np.float32),
        done=np.asarray(dones, dtype=bool),
        success=np.asarray(successes, dtype=bool),
        images={cam: np.asarray(frames, dtype=np.uint8) for cam, frames in images.items()},
        sim_unstable=unstable,
    )


def spec_to_dict(spec: EpisodeSpec) -> dict[str, Any]:
    return asdict(spec)
