"""With `--env.camera_names`, collect stores camera frames as video that stock LeRobot decodes."""

from __future__ import annotations

from pathlib import Path

import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from lerobot_awac.data.collect import CollectConfig, CollectEnvConfig, DatasetConfig, collect
from lerobot_awac.envs.robosuite_env import RobosuiteEnv


def rendering_available() -> bool:
    env = RobosuiteEnv(task="Lift", camera_names="agentview", camera_size=32)
    try:
        env.reset(seed=0)
        return True
    except Exception:  # noqa: BLE001 - no offscreen GL on this machine
        return False
    finally:
        env.close()


@pytest.mark.slow
def test_camera_frames_are_recorded_as_video(tmp_path: Path):
    if not rendering_available():
        pytest.skip("offscreen rendering unavailable (set MUJOCO_GL=egl or osmesa)")
    cfg = CollectConfig(
        env=CollectEnvConfig(task="Lift", camera_names="agentview", camera_size=48),
        dataset=DatasetConfig(repo_id="local/cam", root=str(tmp_path / "ds")),
        expert_episodes=1,
        suboptimal_episodes=0,
        num_workers=1,
    )
    collect(cfg)
    dataset = LeRobotDataset("local/cam", root=tmp_path / "ds", video_backend="pyav")
    assert dataset.meta.video_keys == ["observation.images.agentview"]
    image = dataset[5]["observation.images.agentview"]
    assert tuple(image.shape) == (3, 48, 48)
    assert 0.05 < float(image.mean()) < 0.95  # a real picture, not a black frame
