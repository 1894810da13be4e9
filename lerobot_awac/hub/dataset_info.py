"""What the card says about the training data, read from the dataset's own metadata when it is on this machine.

`train_config.json` names the dataset (`dataset.repo_id`, `dataset.root`, `dataset.episodes`). When the root exists,
episodes and frames come from LeRobot's `meta/info.json` (or the per-episode lengths, for a subset), and the episode
sources from the collector's sidecar `meta/awac_episodes.jsonl`. Whatever cannot be read is left out, never guessed.
"""

from __future__ import annotations

import json
import logging
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

logger = logging.getLogger(__name__)

SIDECAR = "meta/awac_episodes.jsonl"


@dataclass(frozen=True)
class SourceCount:
    episodes: int
    successes: int | None  # episodes that reached the task's success, when the sidecar records it


@dataclass(frozen=True)
class DatasetFacts:
    repo_id: str | None
    episodes: int | None = None  # episodes trained on
    total_episodes: int | None = None  # episodes in the dataset (differs when training used a subset)
    frames: int | None = None
    fps: int | None = None
    robot_type: str | None = None
    tasks: tuple[str, ...] = ()
    sources: dict[str, SourceCount] = field(default_factory=dict)


def dataset_root(dataset_cfg: dict[str, Any]) -> Path | None:
    """The local root LeRobot would read: `dataset.root`, else `$HF_LEROBOT_HOME/<repo_id>`."""
    if dataset_cfg.get("root"):
        return Path(dataset_cfg["root"]).expanduser()
    if dataset_cfg.get("repo_id"):
        from lerobot.utils.constants import HF_LEROBOT_HOME

        return Path(HF_LEROBOT_HOME) / dataset_cfg["repo_id"]
    return None


def _episode_lengths(root: Path) -> dict[int, int]:
    import pandas as pd

    files = sorted((root / "meta" / "episodes").glob("*/*.parquet"))
    if not files:
        return {}
    frame = pd.concat([pd.read_parquet(f, columns=["episode_index", "length"]) for f in files])
    return dict(zip(frame["episode_index"].astype(int), frame["length"].astype(int), strict=True))


def _tasks(root: Path) -> tuple[str, ...]:
    import pandas as pd

    path = root / "meta" / "tasks.parquet"
    return tuple(str(t) for t in pd.read_parquet(path).index) if path.exists() else ()


def _episode_sources(root: Path) -> list[dict[str, Any]]:
    """Rows of the collector's sidecar (its own reader when the data package has one), [] without a sidecar."""
    if not (root / SIDECAR).exists():
        return []
    try:
        from lerobot_awac.data.writer import read_episode_sources
    except ImportError:
        lines = (root / SIDECAR).read_text().splitlines()
        return [json.loads(line) for line in lines if line.strip()]
    return [
        {"episode_index": e.episode_index, "source": e.source, "success": e.success} for e in read_episode_sources(root)
    ]


def read_dataset_facts(dataset_cfg: dict[str, Any]) -> DatasetFacts:
    """Facts about the dataset `dataset_cfg` (train_config.json's `dataset`) names; only the repo id if not local."""
    repo_id = dataset_cfg.get("repo_id")
    root = dataset_root(dataset_cfg)
    if root is None or not (root / "meta" / "info.json").is_file():
        if repo_id:
            logger.info("dataset %s is not on this machine (%s): the card names it without statistics", repo_id, root)
        return DatasetFacts(repo_id=repo_id)
    info = json.loads((root / "meta" / "info.json").read_text())
    subset = dataset_cfg.get("episodes")
    total_episodes, frames = info.get("total_episodes"), info.get("total_frames")
    episodes = total_episodes
    if subset is not None:
        lengths = _episode_lengths(root)
        episodes = len(subset)
        frames = sum(lengths[i] for i in subset) if all(i in lengths for i in subset) else None
    rows = [r for r in _episode_sources(root) if subset is None or r["episode_index"] in set(subset)]
    if rows and len(rows) != episodes:  # a sidecar that does not cover the data would misstate the mix
        logger.warning("%s describes %d of %s episodes: the card leaves the sources out", SIDECAR, len(rows), episodes)
        rows = []
    counts = Counter(r["source"] for r in rows)
    has_success = all(isinstance(r.get("success"), bool) for r in rows)
    sources = {
        name: SourceCount(n, sum(r["success"] for r in rows if r["source"] == name) if has_success else None)
        for name, n in sorted(counts.items())
    }
    return DatasetFacts(
        repo_id=repo_id,
        episodes=episodes,
        total_episodes=total_episodes,
        frames=frames,
        fps=info.get("fps"),
        robot_type=info.get("robot_type"),
        tasks=_tasks(root),
        sources=sources,
    )
