"""Fail early, and readably, when a policy was built for other observations/actions than the env produces.

Without these checks a mismatch surfaces as `The size of tensor a (13) must match the size of tensor b (9)` deep in
LeRobot's normaliser.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from lerobot.configs import PipelineFeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.envs.utils import env_to_policy_features
from lerobot.processor import ObservationProcessorStep, ProcessorStepRegistry

FIX_HINT = (
    "Use a policy trained on this task/robot/camera layout, or set --env.task/--env.robots/--env.camera_names to the "
    "ones the policy was trained on."
)


def _describe(env_config: EnvConfig) -> str:
    robots = getattr(env_config, "robots", None)
    return f"env {env_config.type} {env_config.task}" + (f"/{robots}" if robots else "")


def check_policy_matches_env(policy_config: Any, env_config: EnvConfig) -> None:
    """Raise a ValueError naming the key and both shapes where `policy_config`'s features differ from the env's.

    Every policy input must be produced by the env with the same shape; the policy's action must have the env's
    shape. Env outputs the policy does not use (e.g. an extra camera) are fine.
    """
    env_features: dict[str, PolicyFeature] = env_to_policy_features(env_config)
    where = _describe(env_config)
    problems: list[str] = []
    expected = {**policy_config.input_features, **policy_config.output_features}
    for key, feature in expected.items():
        if key not in env_features:
            problems.append(f"policy needs {key!r} {tuple(feature.shape)} but {where} does not produce it")
        elif tuple(feature.shape) != tuple(env_features[key].shape):
            problems.append(
                f"{key!r}: policy has shape {tuple(feature.shape)}, {where} has shape {tuple(env_features[key].shape)}"
            )
    if problems:
        raise ValueError("policy and env features do not match:\n  " + "\n  ".join(problems) + "\n" + FIX_HINT)


@ProcessorStepRegistry.register(name="lerobot_awac_observation_shape_check")
@dataclass
class ObservationShapeCheckStep(ObservationProcessorStep):
    """First step of a policy's preprocessor: observations of the wrong shape stop with both shapes named.

    Stock `lerobot-eval` gives a policy no view of the env, so the check runs on the observations themselves. Only
    trailing dims are compared, so batched (B, D) and stacked (B, T, D) observations pass.
    """

    expected_shapes: dict[str, list[int]] = field(default_factory=dict)

    @classmethod
    def from_features(cls, input_features: Mapping[str, PolicyFeature]) -> ObservationShapeCheckStep:
        return cls(expected_shapes={key: list(feature.shape) for key, feature in input_features.items()})

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        for key, shape in self.expected_shapes.items():
            if key not in observation:
                raise ValueError(
                    f"the policy needs {key!r} {tuple(shape)}, but the observation only has "
                    f"{sorted(k for k in observation if k.startswith('observation'))}. {FIX_HINT}"
                )
            got = tuple(getattr(observation[key], "shape", ()))
            if len(got) < len(shape) or got[len(got) - len(shape) :] != tuple(shape):
                raise ValueError(
                    f"{key!r}: the policy expects shape {tuple(shape)} per sample, the observation has {got}. "
                    + FIX_HINT
                )
        return observation

    def get_config(self) -> dict[str, Any]:
        return {"expected_shapes": self.expected_shapes}

    def transform_features(
        self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]
    ) -> dict[PipelineFeatureType, dict[str, PolicyFeature]]:
        return features
