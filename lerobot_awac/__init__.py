"""AWAC for LeRobot. Importing this package registers the `awac` policy and the `robosuite` env config."""

from lerobot_awac.policy.configuration_awac import AWACConfig  # noqa: F401  (registers "awac")

try:  # the env config is light (robosuite is imported lazily by the env itself)
    from lerobot_awac.envs.configuration import RobosuiteEnvConfig  # noqa: F401  (registers "robosuite")
except ImportError:  # pragma: no cover - envs package not built yet
    pass

__version__ = "0.1.0"
