"""Pre/post-processing for AWAC: state features normalised from dataset stats, actions left as they are."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch
from lerobot.processor import PolicyAction, PolicyProcessorPipeline, make_default_pre_post_processors

from lerobot_awac.envs.checks import ObservationShapeCheckStep
from lerobot_awac.policy.configuration_awac import AWACConfig


def make_awac_pre_post_processors(
    config: AWACConfig,
    dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None,
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]],
    PolicyProcessorPipeline[PolicyAction, PolicyAction],
]:
    """LeRobot's standard pipelines (rename → batch → device → normalise; unnormalise → cpu).

    `config.normalization_mapping` makes STATE/ENV mean-std and ACTION identity, so robosuite's [-1, 1] OSC actions
    mean the same thing offline, online and in the env. A shape check runs first, so a policy evaluated in an env
    with other observations (stock `lerobot-eval` gives neither side a view of the other) fails with both shapes
    named instead of a broadcast error inside the normaliser.
    """
    pre, post = make_default_pre_post_processors(config, floor_state_std(config, dataset_stats))
    pre.steps.insert(0, ObservationShapeCheckStep.from_features(config.input_features))
    return pre, post


def floor_state_std(config: AWACConfig, dataset_stats: dict[str, dict[str, Any]] | None) -> dict | None:
    """A copy of the stats whose state std is at least `config.min_state_std` (see AWACConfig)."""
    if dataset_stats is None:
        return None
    stats = copy.deepcopy(dataset_stats)
    for key in config.state_feature_keys:
        if key in stats and "std" in stats[key]:
            std = stats[key]["std"]
            if isinstance(std, torch.Tensor):
                stats[key]["std"] = std.clamp_min(config.min_state_std)
            else:
                stats[key]["std"] = np.maximum(np.asarray(std, dtype=np.float64), config.min_state_std)
    return stats
