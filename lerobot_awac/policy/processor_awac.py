"""Pre/post-processing for AWAC: state features normalised from dataset stats, actions left as they are."""

from __future__ import annotations

from typing import Any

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
    pre, post = make_default_pre_post_processors(config, dataset_stats)
    pre.steps.insert(0, ObservationShapeCheckStep.from_features(config.input_features))
    return pre, post
