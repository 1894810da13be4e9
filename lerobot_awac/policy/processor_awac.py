"""Pre/post-processing for AWAC: state features normalised from dataset stats, actions left as they are."""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import PolicyAction, PolicyProcessorPipeline, make_default_pre_post_processors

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
    mean the same thing offline, online and in the env.
    """
    return make_default_pre_post_processors(config, dataset_stats)
