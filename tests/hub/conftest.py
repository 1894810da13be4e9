"""Fixtures: one training run on disk (dataset, checkpoint, eval file, curve), shared read-only by the hub tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.hub.helpers import awac_eval_info, make_run, write_dataset


@pytest.fixture(scope="session")
def dataset_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("dataset") / "lift_demos"
    write_dataset(root)
    return root


@pytest.fixture
def run_dir(tmp_path: Path, dataset_root: Path) -> Path:
    """A training output_dir with a checkpoint at step 40, its eval_info.json and curve.png."""
    return make_run(tmp_path / "run", dataset_root=dataset_root, eval_info=awac_eval_info())
