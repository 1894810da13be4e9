"""Registration shim: LeRobot's plugin discovery imports this module by distribution name.

Importing `lerobot_awac` registers the `awac` policy type and the `robosuite` env type.
"""

import lerobot_awac  # noqa: F401
