"""Registration shim: LeRobot's plugin discovery imports this module by distribution name.

Importing it registers the `awac` policy type and the `robosuite` env type with LeRobot's config registries.
"""

from lerobot_awac.envs.configuration import RobosuiteEnvConfig  # noqa: F401  (registers "robosuite")
from lerobot_awac.policy.configuration_awac import AWACConfig  # noqa: F401  (registers "awac")
