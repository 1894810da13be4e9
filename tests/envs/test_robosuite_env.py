"""RobosuiteEnv on the real robosuite scenes: layout, seeding, success, episode ends, failures."""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator

import numpy as np
import pytest

from lerobot_awac.envs import features as F
from lerobot_awac.envs.robosuite_env import RobosuiteEnv

ZERO_ACTION = np.zeros(F.ACTION_DIM)


@pytest.fixture(scope="module")
def task_envs() -> Iterator[dict[str, RobosuiteEnv]]:
    """One low-dim Panda env per task, created on first use (scene creation is the slow part)."""
    envs: dict[str, RobosuiteEnv] = {}
    yield envs
    for env in envs.values():
        env.close()


def get_env(task_envs: dict[str, RobosuiteEnv], task: str) -> RobosuiteEnv:
    if task not in task_envs:
        task_envs[task] = RobosuiteEnv(task=task)
    return task_envs[task]


def live_object_fields(env: RobosuiteEnv) -> list[tuple[str, int]]:
    """The `object` observables robosuite concatenates into `object-state`, in order."""
    rs = env.robosuite_env
    return [
        (name, int(np.asarray(obs.obs).size))
        for name, obs in rs._observables.items()
        if obs.modality == "object" and obs.is_enabled() and obs.is_active()
    ]


@pytest.mark.parametrize("task", sorted(F.TASKS))
def test_every_task_resets_and_steps_with_the_declared_layout(task_envs, task):
    env = get_env(task_envs, task)
    obs, info = env.reset(seed=0)
    assert info == {"is_success": False, "sim_unstable": False}
    assert live_object_fields(env) == list(F.TASKS[task].env_state_fields)
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert obs["agent_pos"].shape == (F.state_dim("Panda"),) and obs["agent_pos"].dtype == np.float32
        assert obs["environment_state"].shape == (F.env_state_dim(task),)
        np.testing.assert_array_equal(obs["agent_pos"], F.state_from_raw(env.robosuite_obs))
        np.testing.assert_array_equal(obs["environment_state"], env.robosuite_obs["object-state"].astype(np.float32))
        assert isinstance(info["is_success"], bool) and info["is_success"] == env.check_success()
        assert reward == float(info["is_success"])
    assert env._max_episode_steps == F.TASKS[task].horizon
    assert env.task_description == F.TASKS[task].description


@pytest.mark.parametrize("task", ["PickPlaceCan", "NutAssemblySquare"])
def test_reset_observation_has_the_eef_relative_object_fields(task_envs, task):
    """robosuite's own reset observation leaves `<obj>_to_robot0_eef_*` at zero; ours must not."""
    env = get_env(task_envs, task)
    obs, _ = env.reset(seed=3)
    assert np.abs(obs["environment_state"][:7]).sum() > 1e-3


@pytest.mark.parametrize("robot", sorted(F.ROBOTS))
def test_every_robot_steps_lift_with_its_state_size(robot):
    env = RobosuiteEnv(task="Lift", robots=robot)
    try:
        obs, _ = env.reset(seed=0)
        obs, *_ = env.step(ZERO_ACTION)
        assert obs["agent_pos"].shape == (F.state_dim(robot),)
        assert env.robosuite_obs["robot0_gripper_qpos"].shape == (F.gripper_dim(robot),)
        assert env.robosuite_env.action_dim == F.ACTION_DIM
    finally:
        env.close()


def _rollout(env: RobosuiteEnv, seed: int, actions: np.ndarray) -> list[dict[str, np.ndarray]]:
    obs, _ = env.reset(seed=seed)
    return [obs] + [env.step(action)[0] for action in actions]


def test_same_seed_gives_the_same_episode_on_fresh_and_reused_envs(task_envs):
    """`hard_reset=False` reuses the sim; a reset must still leave nothing of the previous episode behind."""
    actions = np.random.default_rng(0).uniform(-1, 1, (5, F.ACTION_DIM))
    reused = get_env(task_envs, "Stack")
    _rollout(reused, 123, actions[::-1])
    from_reused = _rollout(reused, 7, actions)
    fresh = RobosuiteEnv(task="Stack")
    try:
        from_fresh = _rollout(fresh, 7, actions)
        other, _ = fresh.reset(seed=8)
    finally:
        fresh.close()
    for obs_fresh, obs_reused in zip(from_fresh, from_reused, strict=True):
        for key in ("agent_pos", "environment_state"):
            np.testing.assert_array_equal(obs_fresh[key], obs_reused[key])
    assert not np.allclose(from_fresh[0]["environment_state"], other["environment_state"])


def test_unseeded_resets_vary_and_leave_the_global_rng_alone(task_envs):
    env = get_env(task_envs, "Lift")
    env.reset(seed=0)
    np.random.seed(42)
    expected_draw = np.random.RandomState(42).rand()
    first, _ = env.reset()
    second, _ = env.reset()
    assert not np.allclose(first["environment_state"], second["environment_state"])
    assert np.random.rand() == expected_draw


# --- success: put the scene in a solved state, then the step's flag must follow the task's own check -------------
def _set_free_joint(rs, joint: str, pos, quat_wxyz=(1.0, 0.0, 0.0, 0.0)) -> None:
    qpos = rs.sim.data.get_joint_qpos(joint).copy()
    qpos[:3], qpos[3:7] = pos, quat_wxyz
    rs.sim.data.set_joint_qpos(joint, qpos)
    rs.sim.data.set_joint_qvel(joint, np.zeros(6))


def _lift_cube(rs) -> None:
    joint = rs.cube.joints[0]
    _set_free_joint(rs, joint, rs.sim.data.get_joint_qpos(joint)[:3] + [0.0, 0.0, 0.1])


def _can_into_its_bin(rs) -> None:
    i = rs.object_to_id["can"]
    target = rs.target_bin_placements[i]
    _set_free_joint(rs, rs.objects[i].joints[0], [target[0], target[1], rs.bin2_pos[2] + 0.06])


def _open_door(rs) -> None:
    rs.sim.data.qpos[rs.handle_qpos_addr] = 1.5
    rs.sim.data.qpos[rs.hinge_qpos_addr] = 0.5


def _cube_a_on_cube_b(rs) -> None:
    below = rs.sim.data.body_xpos[rs.cubeB_body_id].copy()
    _set_free_joint(rs, rs.cubeB.joints[0], below)
    _set_free_joint(rs, rs.cubeA.joints[0], below + [0.0, 0.0, 0.048])


def _nut_onto_peg(rs) -> None:
    peg = rs.sim.data.body_xpos[rs.peg1_body_id]
    nut = rs.nuts[rs.nut_to_id["square"]]
    _set_free_joint(rs, nut.joints[0], [peg[0], peg[1], rs.table_offset[2] + 0.02])


SOLVE: dict[str, Callable] = {
    "Lift": _lift_cube,
    "PickPlaceCan": _can_into_its_bin,
    "Door": _open_door,
    "Stack": _cube_a_on_cube_b,
    "NutAssemblySquare": _nut_onto_peg,
}


@pytest.mark.parametrize("task", sorted(SOLVE))
def test_success_flag_follows_the_tasks_own_check(task_envs, task):
    env = get_env(task_envs, task)
    env.reset(seed=0)
    *_, info = env.step(ZERO_ACTION)
    assert info["is_success"] is False and not env.check_success()
    SOLVE[task](env.robosuite_env)
    env.robosuite_env.sim.forward()
    for _ in range(5):  # a placed object may need a step or two to settle into contact (Stack)
        _, reward, terminated, truncated, info = env.step(ZERO_ACTION)
        assert info["is_success"] == env.check_success()
        if info["is_success"]:
            break
    assert info["is_success"] is True
    assert (reward, terminated, truncated) == (1.0, True, False)


def test_success_does_not_end_the_episode_when_termination_is_off():
    env = RobosuiteEnv(task="Lift", terminate_on_success=False)
    try:
        env.reset(seed=0)
        _lift_cube(env.robosuite_env)
        env.robosuite_env.sim.forward()
        _, reward, terminated, truncated, info = env.step(ZERO_ACTION)
        assert info["is_success"] and reward == 1.0 and not terminated and not truncated
        env.step(ZERO_ACTION)  # still running
    finally:
        env.close()


def test_shaped_reward_is_dense_and_below_success():
    env = RobosuiteEnv(task="Lift", reward_shaping=True)
    try:
        env.reset(seed=0)
        _, reward, _, _, info = env.step(ZERO_ACTION)
        assert not info["is_success"] and 0.0 < reward < 1.0
    finally:
        env.close()


# --- episode ends ---------------------------------------------------------------------------------------------------
def test_timeout_is_a_truncation_not_a_termination():
    env = RobosuiteEnv(task="Door", horizon=4)
    try:
        env.reset(seed=0)
        ends = [env.step(ZERO_ACTION)[2:4] for _ in range(4)]
        assert ends == [(False, False)] * 3 + [(False, True)]
        with pytest.raises(RuntimeError, match="call reset"):
            env.step(ZERO_ACTION)
        env.reset(seed=0)
        env.step(ZERO_ACTION)
    finally:
        env.close()


def test_unstable_simulation_truncates_as_a_logged_failure(task_envs, caplog, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    env = get_env(task_envs, "Lift")
    env.reset(seed=0)
    env.robosuite_env.sim.data.qvel[:] = 1e12
    with caplog.at_level(logging.WARNING, logger="lerobot_awac.envs.robosuite_env"):
        obs, reward, terminated, truncated, info = env.step(ZERO_ACTION)
    assert (reward, terminated, truncated) == (0.0, False, True)
    assert info == {"is_success": False, "sim_unstable": True}
    assert obs in env.observation_space
    assert "unstable" in caplog.text
    env.reset(seed=0)  # the next episode (of an evaluation) goes on normally
    assert env.step(ZERO_ACTION)[4]["sim_unstable"] is False


# --- bad input ------------------------------------------------------------------------------------------------------
def test_unknown_task_or_robot_lists_the_valid_names():
    with pytest.raises(ValueError, match=r"'Lfit'.*\['Door', 'Lift', 'NutAssemblySquare', 'PickPlaceCan', 'Stack'\]"):
        RobosuiteEnv(task="Lfit")
    with pytest.raises(ValueError, match=r"'Baxter'.*Kinova3.*Sawyer"):
        RobosuiteEnv(task="Lift", robots="Baxter")


def test_wrong_action_size_names_both_shapes(task_envs):
    env = get_env(task_envs, "Lift")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(6,\).*\(7,\)"):
        env.step(np.zeros(6))


# --- pixels ---------------------------------------------------------------------------------------------------------
def _rendering_available() -> bool:
    try:
        import mujoco

        mujoco.GLContext(8, 8).free()
        return True
    except Exception:  # noqa: BLE001 - no GL backend on this machine
        return False


needs_gl = pytest.mark.skipif(not _rendering_available(), reason="no offscreen GL (set MUJOCO_GL=egl or osmesa)")


@needs_gl
def test_render_returns_an_rgb_frame(task_envs):
    env = get_env(task_envs, "Lift")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (env.render_size, env.render_size, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # a real picture, not a blank placeholder


@needs_gl
def test_camera_observations_match_the_declared_features():
    env = RobosuiteEnv(task="Lift", camera_names="agentview,robot0_eye_in_hand", camera_size=32)
    try:
        obs, _ = env.reset(seed=0)
        obs, *_ = env.step(ZERO_ACTION)
        assert obs in env.observation_space
        for cam in ("agentview", "robot0_eye_in_hand"):
            image = obs["pixels"][cam]
            assert image.shape == (32, 32, 3) and image.dtype == np.uint8 and image.std() > 1
        raw = env.robosuite_obs["agentview_image"]
        np.testing.assert_array_equal(obs["pixels"]["agentview"], raw[::-1])  # upright rows
    finally:
        env.close()


def test_render_without_gl_warns_and_returns_black_frames(monkeypatch, caplog):
    import mujoco

    def no_gl(*args, **kwargs):
        raise mujoco.FatalError("gladLoadGL error")

    env = RobosuiteEnv(task="Lift", render_size=16)
    try:
        env.reset(seed=0)
        monkeypatch.setattr(mujoco, "Renderer", no_gl)
        with caplog.at_level(logging.WARNING, logger="lerobot_awac.envs.robosuite_env"):
            frames = [env.render(), env.render()]
        assert all(f.shape == (16, 16, 3) and not f.any() for f in frames)
        assert caplog.text.count("offscreen rendering is unavailable") == 1
    finally:
        env.close()


def test_unknown_camera_lists_the_scenes_cameras():
    env = RobosuiteEnv(task="Lift", camera_names="fronview")
    with pytest.raises(ValueError, match=r"unknown camera\(s\) \['fronview'\].*'frontview'.*'agentview'"):
        env.reset(seed=0)
