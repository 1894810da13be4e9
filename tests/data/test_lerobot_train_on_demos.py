"""Stock `lerobot-train --policy.type=awac` trains on what `collect` and `import-robomimic` write."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from lerobot_awac.data.collect import CollectConfig, CollectEnvConfig, DatasetConfig, collect
from lerobot_awac.data.robomimic import ImportConfig, ImportDatasetConfig, import_robomimic
from tests.data.helpers import write_robomimic_hdf5

TRAIN = Path(sys.executable).with_name("lerobot-train")


def lerobot_train(dataset_root: Path, output_dir: Path) -> subprocess.CompletedProcess:
    args = [
        str(TRAIN),
        "--policy.type=awac",
        "--steps=3",
        "--batch_size=8",
        "--num_workers=0",
        f"--output_dir={output_dir}",
        f"--dataset.root={dataset_root}",
        "--dataset.repo_id=local/x",
    ]
    env = {**os.environ, "HF_HUB_OFFLINE": "1"}
    return subprocess.run(args, capture_output=True, text=True, env=env, timeout=600, cwd=output_dir.parent)


def assert_trained(proc: subprocess.CompletedProcess, output_dir: Path) -> None:
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert (output_dir / "checkpoints/last/pretrained_model/model.safetensors").exists()


@pytest.mark.slow
def test_lerobot_train_runs_on_a_collected_dataset(tmp_path: Path):
    cfg = CollectConfig(
        env=CollectEnvConfig(task="Lift"),
        dataset=DatasetConfig(repo_id="local/x", root=str(tmp_path / "ds")),
        expert_episodes=2,
        suboptimal_episodes=2,
        num_workers=1,
    )
    collect(cfg)
    proc = lerobot_train(tmp_path / "ds", tmp_path / "out")
    assert_trained(proc, tmp_path / "out")


@pytest.mark.slow
def test_lerobot_train_runs_on_an_imported_robomimic_dataset(tmp_path: Path):
    hdf5 = tmp_path / "low_dim.hdf5"
    write_robomimic_hdf5(hdf5, lengths=(12, 7, 9))
    import_robomimic(
        ImportConfig(hdf5=str(hdf5), dataset=ImportDatasetConfig(repo_id="local/x", root=str(tmp_path / "ds")))
    )
    proc = lerobot_train(tmp_path / "ds", tmp_path / "out")
    assert_trained(proc, tmp_path / "out")
