"""import-robomimic: exact copies of frames/actions/rewards, our feature layout, and clear refusals of bad input."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from lerobot_awac.data.errors import ConfigError, DatasetConflictError, RobomimicFormatError
from lerobot_awac.data.robomimic import ImportConfig, ImportDatasetConfig, ImportEnvConfig, import_robomimic
from lerobot_awac.data.writer import read_episode_sources
from lerobot_awac.envs.features import dataset_features
from tests.data.helpers import write_robomimic_hdf5

LENGTHS = (12, 7, 9)


def config(hdf5: Path, root: Path, task: str = "Lift", **kwargs) -> ImportConfig:
    return ImportConfig(
        hdf5=str(hdf5),
        env=ImportEnvConfig(task=task),
        dataset=ImportDatasetConfig(repo_id="local/rm", root=str(root)),
        **kwargs,
    )


@pytest.fixture
def hdf5(tmp_path: Path) -> tuple[Path, dict]:
    path = tmp_path / "low_dim.hdf5"
    return path, write_robomimic_hdf5(path, LENGTHS)


def assert_nothing_written(root: Path) -> None:
    assert not root.exists()
    assert not root.with_name(root.name + ".partial").exists()


def test_import_keeps_frames_actions_and_rewards_exactly(tmp_path: Path, hdf5):
    path, written = hdf5
    root = tmp_path / "ds"
    result = import_robomimic(config(path, root))
    assert (result["episodes"], result["frames"]) == (3, sum(LENGTHS))

    dataset = LeRobotDataset("local/rm", root=root)
    assert dataset.num_episodes == 3 and dataset.num_frames == sum(LENGTHS)
    for key, spec in dataset_features("Lift").items():
        assert dataset.meta.features[key]["shape"] == tuple(spec["shape"]), key
    table = dataset.hf_dataset.with_format("numpy")
    start = 0
    for index, n in enumerate(LENGTHS):
        demo = written[f"demo_{index}"]
        rows = slice(start, start + n)
        np.testing.assert_array_equal(np.stack(table["action"][rows]), demo["actions"].astype(np.float32))
        np.testing.assert_array_equal(np.asarray(table["next.reward"][rows]).reshape(-1), demo["rewards"])
        np.testing.assert_array_equal(np.asarray(table["next.done"][rows]).reshape(-1), demo["dones"].astype(bool))
        state = np.concatenate(
            [demo[f"obs/{k}"] for k in ("robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos")], 1
        )
        np.testing.assert_array_equal(np.stack(table["observation.state"][rows]), state.astype(np.float32))
        np.testing.assert_array_equal(
            np.stack(table["observation.environment_state"][rows]), demo["obs/object"].astype(np.float32)
        )
        start += n
    sources = read_episode_sources(root)
    assert [s.params["demo"] for s in sources] == ["demo_0", "demo_1", "demo_2"]
    assert all(s.source == "robomimic" and s.success for s in sources)


def test_filter_key_selects_the_listed_demos(tmp_path: Path, hdf5):
    path, _ = hdf5
    result = import_robomimic(config(path, tmp_path / "ds", filter_key="train"))
    assert (result["episodes"], result["frames"]) == (2, LENGTHS[0] + LENGTHS[2])


def test_rerunning_the_same_import_is_a_no_op(tmp_path: Path, hdf5):
    path, _ = hdf5
    import_robomimic(config(path, tmp_path / "ds"))
    assert import_robomimic(config(path, tmp_path / "ds"))["episodes"] == 3


def test_hdf5_of_another_task_is_refused(tmp_path: Path):
    path = tmp_path / "can.hdf5"
    write_robomimic_hdf5(path, env_name="PickPlaceCan", object_dim=14)
    with pytest.raises(RobomimicFormatError, match="'PickPlaceCan', not 'Lift'"):
        import_robomimic(config(path, tmp_path / "ds"))
    assert_nothing_written(tmp_path / "ds")


def test_missing_key_names_the_demo_and_key(tmp_path: Path):
    path = tmp_path / "broken.hdf5"
    write_robomimic_hdf5(path, drop=("demo_1", "obs/object"))
    with pytest.raises(RobomimicFormatError, match=r"data/demo_1/obs has no 'object'"):
        import_robomimic(config(path, tmp_path / "ds"))
    assert_nothing_written(tmp_path / "ds")


def test_missing_actions_are_refused(tmp_path: Path):
    path = tmp_path / "broken.hdf5"
    write_robomimic_hdf5(path, drop=("demo_0", "actions"))
    with pytest.raises(RobomimicFormatError, match="demo_0 has no 'actions'"):
        import_robomimic(config(path, tmp_path / "ds"))


def test_wrong_object_size_is_refused(tmp_path: Path):
    path = tmp_path / "odd.hdf5"
    write_robomimic_hdf5(path, object_dim=9)
    with pytest.raises(RobomimicFormatError, match=r"obs/object has shape \(12, 9\), expected \(12, 10\)"):
        import_robomimic(config(path, tmp_path / "ds"))


def test_truncated_file_is_refused(tmp_path: Path, hdf5):
    path, _ = hdf5
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(RobomimicFormatError, match="truncated or corrupt"):
        import_robomimic(config(path, tmp_path / "ds"))
    assert_nothing_written(tmp_path / "ds")


def test_non_hdf5_file_is_refused(tmp_path: Path):
    path = tmp_path / "notes.hdf5"
    path.write_text("not an hdf5 file")
    with pytest.raises(RobomimicFormatError, match="not a readable HDF5"):
        import_robomimic(config(path, tmp_path / "ds"))


def test_file_without_env_args_is_refused(tmp_path: Path):
    import h5py

    path = tmp_path / "bare.hdf5"
    with h5py.File(path, "w") as handle:
        handle.create_group("data/demo_0")
    with pytest.raises(RobomimicFormatError, match="no 'env_args'"):
        import_robomimic(config(path, tmp_path / "ds"))


def test_root_holding_another_dataset_is_never_overwritten(tmp_path: Path, hdf5):
    path, _ = hdf5
    root = tmp_path / "ds"
    root.mkdir()
    (root / "precious.txt").write_text("keep me")
    with pytest.raises(DatasetConflictError, match="refusing to overwrite"):
        import_robomimic(config(path, root))
    assert (root / "precious.txt").read_text() == "keep me"


def test_root_holding_a_different_import_is_refused(tmp_path: Path, hdf5):
    path, _ = hdf5
    root = tmp_path / "ds"
    import_robomimic(config(path, root, filter_key="train"))
    with pytest.raises(DatasetConflictError, match="filter_key"):
        import_robomimic(config(path, root))
    assert LeRobotDataset("local/rm", root=root).num_episodes == 2


def test_missing_flags_are_named(tmp_path: Path):
    with pytest.raises(ConfigError, match="--hdf5"):
        import_robomimic(ImportConfig())


def test_cli_reports_bad_input_without_a_traceback(tmp_path: Path):
    path = tmp_path / "can.hdf5"
    write_robomimic_hdf5(path, env_name="PickPlaceCan", object_dim=14)
    cli = Path(sys.executable).with_name("lerobot-awac")
    args = [str(cli), "import-robomimic", f"--hdf5={path}", "--env.task=Lift", "--dataset.repo_id=local/rm"]
    proc = subprocess.run(
        [*args, f"--dataset.root={tmp_path / 'ds'}"], capture_output=True, text=True, env={**os.environ}, timeout=300
    )
    assert proc.returncode == 1
    assert "recorded in robosuite task 'PickPlaceCan'" in proc.stderr
    assert "Traceback" not in proc.stderr
