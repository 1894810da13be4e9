"""AWAC for LeRobot.

Kept light on purpose (no torch import here), so env and data worker processes start fast. Registration of the
`awac` policy type and the `robosuite` env type happens in the modules themselves, which `lerobot_policy_awac` (what
LeRobot's plugin discovery imports) imports.
"""

__version__ = "0.1.0"
