"""robosuite scenes as a LeRobot environment: the gymnasium env, the `robosuite` EnvConfig and the shared layout.

Importing the package registers gymnasium ids `lerobot_awac/robosuite-<Task>`, e.g.
`gym.make("lerobot_awac/robosuite-Lift", robots="UR5e")`; robosuite itself is imported only when a scene is created.
"""

import gymnasium as gym

from lerobot_awac.envs.features import TASKS

for _task in TASKS:
    if f"lerobot_awac/robosuite-{_task}" not in gym.registry:
        gym.register(
            id=f"lerobot_awac/robosuite-{_task}",
            entry_point="lerobot_awac.envs.robosuite_env:RobosuiteEnv",
            kwargs={"task": _task},
        )
