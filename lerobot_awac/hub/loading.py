"""Load a saved AWAC policy and its processors the way LeRobot does, and prove an export acts like its checkpoint."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from lerobot.configs.policies import PreTrainedConfig
from lerobot.policies.factory import make_pre_post_processors

import lerobot_policy_awac  # noqa: F401  (registers `awac` and the processor steps AWAC checkpoints use)
from lerobot_awac.hub.errors import HubError
from lerobot_awac.policy.checks import check_pretrained_source
from lerobot_awac.policy.modeling_awac import AWACPolicy


def load_policy(path: str | Path, device: str = "cpu") -> AWACPolicy:
    """AWACPolicy.from_pretrained on `device`; the config's type is checked before LeRobot parses it."""
    check_pretrained_source(path)
    config = PreTrainedConfig.from_pretrained(path)
    config.device = device
    return AWACPolicy.from_pretrained(path, config=config)


def load_processors(path: str | Path, config: PreTrainedConfig) -> tuple[Any, Any]:
    """The pre/post-processors exactly as lerobot-eval loads them from `--policy.path`."""
    return make_pre_post_processors(config, pretrained_path=str(path))


def probe_observation(policy: AWACPolicy, n: int = 8, seed: int = 0) -> dict[str, torch.Tensor]:
    """A fixed batch of normalised observations with the policy's input shapes."""
    generator = torch.Generator().manual_seed(seed)
    return {
        key: torch.randn(n, *ft.shape, generator=generator)
        for key, ft in policy.config.input_features.items()
        if key in policy.config.state_feature_keys
    }


def verify_export(export_dir: Path, source_dir: Path) -> None:
    """The export loads (policy and processors) and picks exactly the checkpoint's actions."""
    exported, source = load_policy(export_dir), load_policy(source_dir)
    load_processors(export_dir, exported.config)
    obs = probe_observation(source)
    if not torch.equal(exported.select_action(obs), source.select_action(obs)):
        raise HubError(
            f"the export in {export_dir} does not reproduce the actions of {source_dir}; nothing was written."
        )
