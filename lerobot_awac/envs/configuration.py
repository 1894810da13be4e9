"""The LeRobot `EnvConfig` "robosuite": `--env.type=robosuite --env.task=Lift --env.robots=Panda` in stock tools.

Importing this module registers the type (LeRobot's plugin discovery imports `lerobot_awac`, which imports this).
It stays light: robosuite is imported only when an env is created.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from lerobot.configs import PolicyFeature
from lerobot.envs.configs import EnvConfig

from lerobot_awac.envs import checks as _checks  # noqa: F401  (registers ObservationShapeCheckStep for loading)
from lerobot_awac.envs.features import DEFAULT_CAMERA_SIZE, FPS, gripper_dim, raw_env_features, task_spec
from lerobot_awac.envs.robosuite_env import DEFAULT_RENDER_CAMERA, DEFAULT_RENDER_SIZE, parse_camera_names


@EnvConfig.register_subclass("robosuite")
@dataclass
class RobosuiteEnvConfig(EnvConfig):
    """A robosuite 1.5 single-arm task with the default OSC_POSE controller.

    Args:
        task: Lift, PickPlaceCan, Door, Stack or NutAssemblySquare.
        fps: control frequency (Hz) = dataset fps.
        robots: Panda (default), Sawyer, UR5e, Kinova3, IIWA or Jaco.
        horizon: episode length in control steps; None = the task's default (Lift 150 ... NutAssemblySquare 400).
        reward_shaping: robosuite's shaped reward instead of the sparse success reward.
        terminate_on_success: end the episode (terminated=True) on the first successful step.
        camera_names: comma-separated robosuite cameras to observe as `observation.images.<camera>`; "" = low-dim.
        camera_size: square camera resolution.
        render_camera / render_size: the camera and size of `render()` frames (eval videos).
    """

    task: str = "Lift"
    fps: int = FPS
    robots: str = "Panda"
    horizon: int | None = None
    reward_shaping: bool = False
    terminate_on_success: bool = True
    camera_names: str = ""
    camera_size: int = DEFAULT_CAMERA_SIZE
    render_camera: str = DEFAULT_RENDER_CAMERA
    render_size: int = DEFAULT_RENDER_SIZE
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    features_map: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        task_spec(self.task)  # unknown names fail here, listing the valid ones
        gripper_dim(self.robots)
        # Derived from task/robot/cameras, so a loaded config can never carry stale shapes.
        self.features, self.features_map = raw_env_features(
            self.task, self.robots, parse_camera_names(self.camera_names), self.camera_size
        )

    @property
    def package_name(self) -> str:
        return "lerobot_awac.envs"

    @property
    def gym_id(self) -> str:
        return f"lerobot_awac/robosuite-{self.task}"

    @property
    def gym_kwargs(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "robots": self.robots,
            "horizon": self.horizon,
            "reward_shaping": self.reward_shaping,
            "terminate_on_success": self.terminate_on_success,
            "control_freq": self.fps,
            "camera_names": parse_camera_names(self.camera_names),
            "camera_size": self.camera_size,
            "render_camera": self.render_camera,
            "render_size": self.render_size,
        }

    def create_envs(self, n_envs: int, use_async_envs: bool = False):
        """`{"robosuite": {0: VectorEnv}}`, the layout lerobot-eval and lerobot-train expect."""
        from lerobot_awac.envs.vector import make_vector_env

        return {self.type: {0: make_vector_env(n_envs, use_async_envs, **self.gym_kwargs)}}
