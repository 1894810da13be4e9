"""DemoWriter: LeRobot reads what it writes, the sidecar matches, and a hard kill rolls back to the last checkpoint."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from lerobot_awac.data.writer import (
    CHECKPOINT_FILE,
    EPISODES_FILE,
    DemoWriter,
    atomic_write_text,
    read_episode_sources,
)
from lerobot_awac.envs.features import dataset_features
from tests.data.helpers import synthetic_record

TASK = "lift the red cube"


def new_writer(root: Path) -> DemoWriter:
    return DemoWriter.create(root, "local/test", dataset_features("Lift"), 20, TASK, {"run": 1}, robot_type="Panda")


def test_written_episodes_load_in_stock_lerobot(tmp_path: Path):
    root = tmp_path / "ds"
    writer = new_writer(root)
    records = [synthetic_record(0, 5), synthetic_record(1, 8, success=False)]
    for record in records:
        writer.add(record)
    writer.close(keep_checkpoint=False)

    dataset = LeRobotDataset("local/test", root=root)
    assert (dataset.num_episodes, dataset.num_frames) == (2, 13)
    frame = dataset[5 + 3]  # episode 1, frame 3
    np.testing.assert_allclose(frame["observation.state"].numpy(), records[1].state[3])
    np.testing.assert_allclose(frame["action"].numpy(), records[1].action[3])
    assert frame["next.done"].shape == () and not bool(frame["next.done"])
    last = dataset[4]
    assert bool(last["next.done"]) and bool(last["next.success"]) and float(last["next.reward"]) == 1.0
    assert frame["task"] == TASK
    assert not (root / CHECKPOINT_FILE).exists()


def test_sidecar_records_source_success_and_length(tmp_path: Path):
    root = tmp_path / "ds"
    writer = new_writer(root)
    writer.add(synthetic_record(0, 5))
    writer.add(synthetic_record(1, 8, success=False))
    writer.close()
    sources = read_episode_sources(root)
    assert [(s.episode_index, s.source, s.success, s.length) for s in sources] == [
        (0, "expert", True, 5),
        (1, "play", False, 8),
    ]
    assert sources[1].params == {"toggle_prob": 0.05}
    assert sources[0].extra["env_seed"] == 10


def test_sidecar_reader_names_the_missing_file(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="awac_episodes.jsonl"):
        read_episode_sources(tmp_path)


def test_out_of_order_episode_is_refused(tmp_path: Path):
    writer = new_writer(tmp_path / "ds")
    with pytest.raises(RuntimeError, match="expects episode 0"):
        writer.add(synthetic_record(1, 4))
    writer.close()


def test_hard_kill_rolls_back_to_the_last_checkpoint(tmp_path: Path):
    """A process killed mid-run (no finalize, footer-less parquet) resumes from its checkpoint, losing nothing saved."""
    root = tmp_path / "ds"
    script = textwrap.dedent(
        f"""
        import os
        from pathlib import Path
        from tests.data.helpers import synthetic_record
        from tests.data.test_dataset_writer import new_writer
        writer = new_writer(Path({str(root)!r}))
        for i in range(3):
            writer.add(synthetic_record(i, 6))
        writer.checkpoint()
        for i in range(3, 5):
            writer.add(synthetic_record(i, 6))
        os._exit(9)  # no finalize: the files written since the checkpoint are unreadable
        """
    )
    subprocess.run([sys.executable, "-c", script], check=False, cwd=Path(__file__).parents[2])
    assert len((root / EPISODES_FILE).read_text().splitlines()) == 5

    writer = DemoWriter.resume(root, "local/test", TASK)
    assert writer.num_episodes == 3
    writer.add(synthetic_record(3, 4))
    writer.close(keep_checkpoint=False)
    dataset = LeRobotDataset("local/test", root=root)
    assert (dataset.num_episodes, dataset.num_frames) == (4, 22)
    assert [s.episode_index for s in read_episode_sources(root)] == [0, 1, 2, 3]
    np.testing.assert_allclose(dataset[18]["observation.state"][0].item(), 3.0)  # episode 3 starts at frame 18


def test_atomic_write_leaves_old_content_on_failure(tmp_path: Path):
    path = tmp_path / "f.json"
    atomic_write_text(path, json.dumps({"a": 1}))

    with pytest.raises(TypeError):
        atomic_write_text(path, 123)  # type: ignore[arg-type]
    assert json.loads(path.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["f.json"]
