"""AWAC as a LeRobot policy type (`awac`): config, model (actor + twin-Q critic head), processors.

Importing any module of this package registers the `awac` config type and the observation-shape processor step
that every saved AWAC preprocessor names, so `from_pretrained` + `make_pre_post_processors` work without importing
`lerobot_policy_awac` first.
"""

from lerobot_awac.envs import checks as _shape_check_step  # noqa: F401  (registers lerobot_awac_observation_shape_check)
from lerobot_awac.policy.configuration_awac import AWACConfig

__all__ = ["AWACConfig"]
