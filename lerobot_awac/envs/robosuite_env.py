"""A gymnasium Env around one robosuite 1.5 scene, speaking LeRobot's raw observation keys.

Episode ends follow docs/ARCHITECTURE.md: success (with `terminate_on_success`) is a termination; the horizon and a
MuJoCo instability are truncations, so a critic bootstraps through them.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from collections.abc import Iterator, Sequence
from typing import Any

if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    # mujoco picks its GL backend when first imported; headless, GLFW cannot work. EGL is what robosuite forces too.
    os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from lerobot_awac.envs.features import (
    ACTION_DIM,
    DEFAULT_CAMERA_SIZE,
    FPS,
    RAW_ENV_STATE_KEY,
    RAW_PIXELS_KEY,
    RAW_STATE_KEY,
    env_state_from_raw,
    gripper_dim,
    state_dim,
    state_from_raw,
    task_spec,
)

logger = logging.getLogger(__name__)

DEFAULT_RENDER_CAMERA = "agentview"
DEFAULT_RENDER_SIZE = 256


def parse_camera_names(camera_names: str | Sequence[str] | None) -> tuple[str, ...]:
    """Accept "agentview,robot0_eye_in_hand" (CLI) as well as a sequence; "" or None means no cameras."""
    if not camera_names:
        return ()
    if isinstance(camera_names, str):
        camera_names = camera_names.split(",")
    return tuple(name.strip() for name in camera_names if name.strip())


class RobosuiteEnv(gym.Env):
    """One robosuite manipulation task with the default OSC_POSE controller (actions in [-1, 1])."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": FPS}

    def __init__(
        self,
        task: str = "Lift",
        robots: str = "Panda",
        horizon: int | None = None,
        reward_shaping: bool = False,
        terminate_on_success: bool = True,
        control_freq: int = FPS,
        camera_names: str | Sequence[str] = (),
        camera_size: int = DEFAULT_CAMERA_SIZE,
        render_mode: str | None = "rgb_array",
        render_camera: str = DEFAULT_RENDER_CAMERA,
        render_size: int = DEFAULT_RENDER_SIZE,
        hard_reset: bool = False,
    ):
        super().__init__()
        spec = task_spec(task)
        gripper_dim(robots)  # validates the robot name
        if horizon is not None and horizon < 1:
            raise ValueError(f"horizon must be >= 1 control steps, got {horizon}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r} is not supported: use 'rgb_array' or None")
        self.task = task
        self.robots = robots
        self.reward_shaping = reward_shaping
        self.terminate_on_success = terminate_on_success
        self.control_freq = control_freq
        self.camera_names = parse_camera_names(camera_names)
        self.camera_size = camera_size
        self.render_mode = render_mode
        self.render_camera = render_camera
        self.render_size = render_size
        self.hard_reset = hard_reset
        self.task_description = spec.description
        self._max_episode_steps = horizon if horizon is not None else spec.horizon
        self.metadata = {**self.metadata, "render_fps": control_freq}

        obs_spaces: dict[str, spaces.Space] = {
            RAW_STATE_KEY: spaces.Box(-np.inf, np.inf, shape=(state_dim(robots),), dtype=np.float32),
            RAW_ENV_STATE_KEY: spaces.Box(-np.inf, np.inf, shape=(spec.env_state_dim,), dtype=np.float32),
        }
        if self.camera_names:
            image = spaces.Box(0, 255, shape=(camera_size, camera_size, 3), dtype=np.uint8)
            obs_spaces[RAW_PIXELS_KEY] = spaces.Dict({cam: image for cam in self.camera_names})
        self.observation_space = spaces.Dict(obs_spaces)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)

        # Created at the first reset, inside the (async) worker, so each process owns its GL context.
        self._env: Any = None
        self._raw_obs: dict[str, Any] | None = None
        self._rng = np.random.RandomState()
        self._steps = 0
        self._episode_over = True
        self._renderer: Any = None
        self._render_unavailable = False

    # ----------------------------------------------------------------------------------------------- public state
    @property
    def robosuite_env(self) -> Any:
        """The underlying robosuite env (None before the first reset)."""
        return self._env

    @property
    def robosuite_obs(self) -> dict[str, Any]:
        """The latest raw robosuite observation dict (what scripted experts read)."""
        if self._raw_obs is None:
            raise RuntimeError("no observation yet: call reset() first")
        return self._raw_obs

    def check_success(self) -> bool:
        """The task's own success test on the current sim state."""
        if self._env is None:
            raise RuntimeError("the robosuite scene does not exist yet: call reset() first")
        return bool(self._env._check_success())

    # ---------------------------------------------------------------------------------------------- gym interface
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if self._env is None:
            # Construction draws from the RNG too; a throwaway stream keeps `reset(seed=s)` identical on a fresh and
            # on a reused env.
            with _global_np_random(np.random.RandomState(0)):
                self._env = self._make_robosuite_env(self.camera_names)
        if seed is not None:
            self._rng = np.random.RandomState(seed)
        with _global_np_random(self._rng):
            self._env.reset()
        if self.hard_reset and self._renderer is not None:  # a hard reset rebuilt the model the renderer drew
            self._renderer.close()
            self._renderer = None
        # robosuite computes the eef-relative object fields (e.g. Can_to_robot0_eef_pos) from an observation cache
        # that `reset()` has just cleared, so they come out as zeros; a second pass fills them in.
        self._raw_obs = self._env._get_observations(force_update=True)
        self._steps = 0
        self._episode_over = False
        return self._format_obs(self._raw_obs), {"is_success": False, "sim_unstable": False}

    def step(self, action: np.ndarray):
        if self._env is None or self._episode_over:
            raise RuntimeError("the episode is over (or never started): call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (ACTION_DIM,):
            raise ValueError(
                f"action has shape {action.shape} but robosuite's OSC_POSE controller expects ({ACTION_DIM},) "
                "(3 position + 3 axis-angle + 1 gripper): check the policy's output feature against the env"
            )
        sim_data = self._env.sim.data._data
        _clear_instability_warnings(sim_data)
        try:
            with _global_np_random(self._rng):
                raw_obs, shaped_reward, _, _ = self._env.step(action)
        except (mujoco.FatalError, FloatingPointError, np.linalg.LinAlgError) as exc:
            # what MuJoCo (buffer overflow) and robosuite's controllers (NaN Jacobians) raise when the physics blew up
            return self._end_unstable(f"{type(exc).__name__}: {exc}")
        problem = _instability(sim_data)
        if problem is not None:
            return self._end_unstable(problem)
        self._raw_obs = raw_obs
        self._steps += 1
        success = bool(self._env._check_success())
        reward = float(shaped_reward) if self.reward_shaping else float(success)
        terminated = success and self.terminate_on_success
        truncated = not terminated and self._steps >= self._max_episode_steps
        self._episode_over = terminated or truncated
        info = {"is_success": success, "sim_unstable": False}
        return self._format_obs(raw_obs), reward, terminated, truncated, info

    def render(self) -> np.ndarray:
        """An RGB frame (H, W, 3, uint8) from `render_camera`, black with a warning if offscreen GL is unavailable."""
        if self._env is None:
            raise RuntimeError("nothing to render yet: call reset() first")
        if self._renderer is None and not self._render_unavailable:
            self._renderer = self._make_renderer()
        if self._renderer is None:
            return np.zeros((self.render_size, self.render_size, 3), dtype=np.uint8)
        self._renderer.update_scene(self._env.sim.data._data, camera=self.render_camera, scene_option=_VISUAL_GEOMS)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._env is not None:
            self._env.close()
            self._env = None

    # ------------------------------------------------------------------------------------------------- internals
    def _make_robosuite_env(self, cameras: tuple[str, ...]) -> Any:
        try:
            return self._make_robosuite_scene(cameras)
        except ValueError as exc:
            if not cameras or "_image is invalid" not in str(exc):
                raise
            probe = self._make_robosuite_scene(())
            known = list(probe.sim.model.camera_names)
            probe.close()
            unknown = [cam for cam in cameras if cam not in known]
            raise ValueError(
                f"unknown camera(s) {unknown} for robosuite {self.task}/{self.robots}: choose from {known} "
                "(e.g. --env.camera_names=agentview,robot0_eye_in_hand)"
            ) from exc

    def _make_robosuite_scene(self, cameras: tuple[str, ...]) -> Any:
        import robosuite
        from robosuite.controllers import load_composite_controller_config

        from lerobot_awac.envs.robosuite_compat import install_mesh_inertia_fix

        install_mesh_inertia_fix()  # Sawyer's model does not compile on MuJoCo 3.9 otherwise
        return robosuite.make(
            task_spec(self.task).robosuite_name,
            robots=self.robots,
            controller_configs=load_composite_controller_config(robot=self.robots),
            has_renderer=False,
            has_offscreen_renderer=bool(cameras),
            use_camera_obs=bool(cameras),
            camera_names=list(cameras) or DEFAULT_RENDER_CAMERA,
            camera_heights=self.camera_size,
            camera_widths=self.camera_size,
            use_object_obs=True,
            reward_shaping=self.reward_shaping,
            control_freq=self.control_freq,
            horizon=self._max_episode_steps,
            ignore_done=True,  # the horizon is ours: robosuite would report it as `done` and then refuse to step
            hard_reset=self.hard_reset,
        )

    def _format_obs(self, raw_obs: dict[str, Any]) -> dict[str, Any]:
        obs: dict[str, Any] = {RAW_STATE_KEY: state_from_raw(raw_obs), RAW_ENV_STATE_KEY: env_state_from_raw(raw_obs)}
        if self.camera_names:
            # robosuite renders with OpenGL's bottom-up rows; flip to the usual top-down image.
            obs[RAW_PIXELS_KEY] = {
                cam: np.ascontiguousarray(raw_obs[f"{cam}_image"][::-1]) for cam in self.camera_names
            }
        return obs

    def _end_unstable(self, problem: str):
        """Truncate the episode as a failure; the observation is the last good one."""
        logger.warning(
            "robosuite %s/%s: MuJoCo simulation became unstable after %d steps (%s); ending the episode as a failure",
            self.task,
            self.robots,
            self._steps,
            problem,
        )
        self._steps += 1
        self._episode_over = True
        info = {"is_success": False, "sim_unstable": True}
        return self._format_obs(self.robosuite_obs), 0.0, False, True, info

    def _make_renderer(self) -> Any:
        try:
            return mujoco.Renderer(self._env.sim.model._model, height=self.render_size, width=self.render_size)
        except Exception as exc:  # noqa: BLE001 - any GL failure means "no rendering", which is optional
            self._render_unavailable = True
            logger.warning(
                "offscreen rendering is unavailable (%s: %s); render() returns black frames. Set MUJOCO_GL=egl "
                "(or osmesa with libosmesa6 installed), or pass --eval.max_episodes_rendered=0 to lerobot-eval",
                type(exc).__name__,
                exc,
            )
            return None


@contextlib.contextmanager
def _global_np_random(rng: np.random.RandomState) -> Iterator[None]:
    """Run robosuite on `rng`: it samples object placements and joint noise from the global `np.random`, so this
    makes seeding per env and leaves the caller's global stream untouched."""
    outer = np.random.get_state()
    np.random.set_state(rng.get_state())
    try:
        yield
    finally:
        rng.set_state(np.random.get_state())
        np.random.set_state(outer)


# robosuite draws its visual geoms (group 1) and hides the collision geoms (group 0); mujoco.Renderer shows both.
_VISUAL_GEOMS = mujoco.MjvOption()
_VISUAL_GEOMS.geomgroup[0] = 0

_INSTABILITY_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")


def _clear_instability_warnings(data: Any) -> None:
    for name in _INSTABILITY_WARNINGS:
        data.warning[getattr(mujoco.mjtWarning, name)].number = 0


def _instability(data: Any) -> str | None:
    """MuJoCo resets the sim and counts a warning when qpos/qvel/qacc blow up; report which one fired."""
    fired = [name for name in _INSTABILITY_WARNINGS if data.warning[getattr(mujoco.mjtWarning, name)].number > 0]
    return ", ".join(fired) + " (simulation is unstable)" if fired else None
