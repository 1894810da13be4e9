"""Input validation for AWAC: bad data fails early with a message that names the problem and the fix."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import torch
from lerobot.utils.constants import ACTION, DONE, REWARD
from safetensors import safe_open
from torch import Tensor

if TYPE_CHECKING:
    from lerobot_awac.policy.configuration_awac import AWACConfig
    from lerobot_awac.policy.modeling_awac import AWACPolicy

HOW_TO_GET_REWARDS = (
    "Record the demonstrations with `lerobot-awac collect` (or `lerobot-awac import-robomimic`), which store "
    "'next.reward' (sparse success reward) and 'next.done' (true terminations only); for an existing dataset, add the "
    "columns with lerobot.datasets.dataset_tools.add_features."
)


def check_dataset_features(config: AWACConfig, features: Mapping[str, Mapping[str, Any]], where: str = "") -> None:
    """Before training: the dataset has rewards and terminations, and its shapes match the policy's."""
    name = f"dataset {where!r}" if where else "the dataset"
    for key in (REWARD, DONE):
        if key not in features:
            raise ValueError(f"{name} has no '{key}' feature, which AWAC needs to learn a critic. {HOW_TO_GET_REWARDS}")
    for key, ft in list(config.input_features.items()) + list(config.output_features.items()):
        if key not in features:
            if key == ACTION or key in config.state_feature_keys:
                raise ValueError(
                    f"Feature mismatch: the policy expects '{key}' with shape {tuple(ft.shape)}, but {name} has no "
                    f"such feature (it has {sorted(features)})."
                )
            continue
        data_shape = tuple(features[key]["shape"])
        if data_shape != tuple(ft.shape):
            raise ValueError(
                f"Feature mismatch for '{key}': the policy expects shape {tuple(ft.shape)}, {name} has {data_shape}. "
                "Train a new policy on this dataset, or use a dataset from the same task and robot."
            )


def require_reward_and_done(batch: Mapping[str, Any]) -> None:
    """A batch without rewards/terminations must never train as if they were zero."""
    if REWARD not in batch:
        raise KeyError(f"The training batch has no '{REWARD}'. {HOW_TO_GET_REWARDS}")
    if not isinstance(batch.get(DONE), Tensor):  # LeRobot's converter turns a missing column into the bool False
        raise KeyError(f"The training batch has no '{DONE}' column. {HOW_TO_GET_REWARDS}")


def check_finite(tensors: Mapping[str, Tensor], episode_index: Tensor | None) -> None:
    """Non-finite inputs poison the critic silently; stop with the episodes they come from."""
    for name, x in tensors.items():
        bad = ~torch.isfinite(x.reshape(x.shape[0], -1)).all(dim=1)
        if bad.any():
            episodes = "unknown episodes"
            if isinstance(episode_index, Tensor):
                episodes = f"episode(s) {sorted({int(e) for e in episode_index.reshape(-1)[bad]})}"
            raise ValueError(
                f"Non-finite values (NaN/inf) in '{name}' of the training batch, from {episodes}. "
                "Drop or re-record those episodes (lerobot.datasets.dataset_tools.delete_episodes)."
            )


def check_checkpoint_tensors(model: AWACPolicy, model_file: str) -> None:
    """config.json and model.safetensors must describe the same networks; actor weights must all be present."""
    expected = model.state_dict()
    with safe_open(model_file, framework="pt") as f:
        stored = {k: tuple(f.get_slice(k).get_shape()) for k in f.keys()}  # noqa: SIM118
    for key, shape in stored.items():
        if key in expected and tuple(expected[key].shape) != shape:
            raise ValueError(
                f"{model_file}: tensor '{key}' has shape {shape}, but config.json describes "
                f"{tuple(expected[key].shape)} (state/action dims or hidden sizes differ). The config and the weights "
                "come from different policies."
            )
    required = [k for k in expected if k.startswith("actor.") or not model.config.export_actor_only]
    missing = [k for k in required if k not in stored]
    if missing:
        raise ValueError(
            f"{model_file} lacks {len(missing)} tensor(s) this AWAC config needs, e.g. {missing[:3]}. "
            "Is it an AWAC checkpoint? (An actor-only export must say export_actor_only=true in config.json.)"
        )
