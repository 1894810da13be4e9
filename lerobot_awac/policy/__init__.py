"""AWAC as a LeRobot policy type (`awac`): config, model (actor + twin-Q critic head), processors."""

from lerobot_awac.policy.configuration_awac import AWACConfig

__all__ = ["AWACConfig"]
