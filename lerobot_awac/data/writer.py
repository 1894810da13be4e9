"""Write recorded episodes into a LeRobotDataset v3, with the per-episode source metadata in a sidecar.

LeRobot's own `create` / `add_frame` / `save_episode` / `finalize` do the writing. Two things are ours:

* `meta/awac_episodes.jsonl`: one line per episode (source, knobs, success, length, seeds). It is *not* an
  `observation.*` column on purpose: LeRobot's preprocessor keeps every `observation.*` key and a policy would take it
  as an input. `read_episode_sources(root)` reads it back.
* Checkpoints. A LeRobotDataset is unreadable until `finalize()` has written the parquet footers, so every
  `checkpoint()` finalizes, records the exact file list and the mutable metadata in `meta/awac_checkpoint.json`
  (atomically), and reopens for appending (LeRobot then starts new files, leaving the checkpointed ones untouched).
  `restore_checkpoint(root)` rolls a dataset that was killed mid-write back to its last checkpoint.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lerobot_awac.envs.features import DONE, REWARD, SUCCESS

if TYPE_CHECKING:  # the reader side (read_episode_sources) must not pull in robosuite
    from lerobot_awac.data.rollout import EpisodeRecord

logger = logging.getLogger(__name__)

RUN_FILE = "meta/awac_run.json"  # how the dataset was made (the config a rerun must match)
EPISODES_FILE = "meta/awac_episodes.jsonl"  # per-episode source metadata
CHECKPOINT_FILE = "meta/awac_checkpoint.json"  # last consistent state of the files (only while writing)
MUTABLE_FILES = ("meta/info.json", "meta/stats.json")  # rewritten by LeRobot at every save_episode
OUR_FILES = (RUN_FILE, EPISODES_FILE, CHECKPOINT_FILE)
# Decoding is never needed while writing; naming the backend skips LeRobot's torchcodec probe (a traceback per call
# on machines without FFmpeg's shared libraries).
VIDEO_BACKEND = "pyav"


def atomic_write_text(path: Path, text: str) -> None:
    """Write `text` to `path` so that a reader sees the old or the new content, never half of it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def read_json(path: Path) -> Any:
    return json.loads(path.read_text())


@dataclass(frozen=True)
class EpisodeSource:
    """What produced one episode of a dataset (a line of `meta/awac_episodes.jsonl`)."""

    episode_index: int
    source: str  # "expert", "correlated", "detour", ..., or "robomimic"
    params: dict[str, Any]
    success: bool
    length: int
    extra: dict[str, Any] = field(default_factory=dict)  # seeds, return, sim_unstable, robomimic demo name...


def read_episode_sources(root: str | Path) -> list[EpisodeSource]:
    """The per-episode source metadata of a dataset written by `lerobot-awac collect` / `import-robomimic`.

    Ordered by episode index. Raises FileNotFoundError naming the file when the dataset has no such metadata.
    """
    path = Path(root) / EPISODES_FILE
    if not path.exists():
        raise FileNotFoundError(
            f"{path} not found: {root} was not written by `lerobot-awac collect` or `lerobot-awac import-robomimic`, "
            "so it has no per-episode source metadata"
        )
    episodes = []
    for line in path.read_text().splitlines():
        if line.strip():
            row = json.loads(line)
            core = {key: row.pop(key) for key in ("episode_index", "source", "params", "success", "length")}
            episodes.append(EpisodeSource(**core, extra=row))
    return sorted(episodes, key=lambda ep: ep.episode_index)


def _dataset_files(root: Path) -> list[str]:
    """Relative paths of LeRobot's files under `root` (ours and temporaries excluded)."""
    files = []
    for path in root.rglob("*"):
        rel = path.relative_to(root).as_posix()
        if path.is_file() and rel not in OUR_FILES and not path.name.startswith("."):
            files.append(rel)
    return sorted(files)


def write_checkpoint(root: Path, num_episodes: int) -> None:
    """Record the finalized dataset at `root` as the state to roll back to."""
    mutable = {rel: (root / rel).read_text() if (root / rel).exists() else None for rel in MUTABLE_FILES}
    files = [rel for rel in _dataset_files(root) if rel not in MUTABLE_FILES]
    write_json(root / CHECKPOINT_FILE, {"episodes": num_episodes, "files": files, "mutable": mutable})


def restore_checkpoint(root: Path) -> int:
    """Roll `root` back to its last checkpoint (a no-op after a clean stop); returns the number of episodes kept.

    Files written after the checkpoint (possibly without parquet footers) are deleted, LeRobot's mutable metadata
    and our sidecar are put back as they were.
    """
    path = root / CHECKPOINT_FILE
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: {root} is not a resumable collection")
    checkpoint = read_json(path)
    keep = set(checkpoint["files"])
    removed = 0
    for rel in _dataset_files(root):
        if rel not in keep and rel not in MUTABLE_FILES:
            (root / rel).unlink()
            removed += 1
    for tmp in root.rglob(".*.tmp"):
        tmp.unlink()
    for rel, text in checkpoint["mutable"].items():
        if text is None:
            (root / rel).unlink(missing_ok=True)
        else:
            atomic_write_text(root / rel, text)
    missing = [rel for rel in keep if not (root / rel).exists()]
    if missing:
        raise RuntimeError(
            f"{root} lost files since its last checkpoint ({missing[:3]}...): it cannot be resumed; "
            "delete it and collect again"
        )
    lines = (root / EPISODES_FILE).read_text().splitlines() if (root / EPISODES_FILE).exists() else []
    atomic_write_text(root / EPISODES_FILE, "".join(line + "\n" for line in lines[: checkpoint["episodes"]]))
    for directory in sorted((p for p in root.rglob("*") if p.is_dir()), key=lambda p: len(p.parts), reverse=True):
        if not any(directory.iterdir()):
            directory.rmdir()
    if removed:
        logger.info(
            "rolled %s back to its last checkpoint (%d episodes); removed %d partial files",
            root,
            checkpoint["episodes"],
            removed,
        )
    return int(checkpoint["episodes"])


class DemoWriter:
    """Appends `EpisodeRecord`s to a LeRobotDataset and keeps the sidecar and checkpoints in step."""

    def __init__(self, dataset: Any, task: str, sidecar: list[dict[str, Any]]):
        self.dataset = dataset
        self.root = Path(dataset.root)
        self.task = task
        self._sidecar = sidecar
        self._camera_keys = [key for key in dataset.meta.features if key.startswith("observation.images.")]

    @classmethod
    def create(
        cls,
        root: Path,
        repo_id: str,
        features: Mapping[str, Any],
        fps: int,
        task: str,
        run_info: Mapping[str, Any],
        robot_type: str | None = None,
        use_videos: bool = True,
    ) -> DemoWriter:
        """A new dataset at `root` (which must not exist), with `run_info` recorded and a first checkpoint."""
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        dataset = LeRobotDataset.create(
            repo_id=repo_id,
            fps=fps,
            features=dict(features),
            root=root,
            robot_type=robot_type,
            use_videos=use_videos,
            video_backend=VIDEO_BACKEND,
        )
        write_json(root / RUN_FILE, dict(run_info))
        atomic_write_text(root / EPISODES_FILE, "")
        write_checkpoint(root, 0)
        return cls(dataset, task, [])

    @classmethod
    def resume(cls, root: Path, repo_id: str, task: str) -> DemoWriter:
        """Reopen a dataset written by `create` for appending, rolled back to its last checkpoint first."""
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        kept = restore_checkpoint(root)
        dataset = LeRobotDataset.resume(repo_id=repo_id, root=root, video_backend=VIDEO_BACKEND)
        if dataset.meta.total_episodes != kept:
            raise RuntimeError(
                f"{root} holds {dataset.meta.total_episodes} episodes but its checkpoint says {kept}: "
                "it was modified outside `lerobot-awac`; delete it and collect again"
            )
        sidecar = [json.loads(line) for line in (root / EPISODES_FILE).read_text().splitlines() if line.strip()]
        return cls(dataset, task, sidecar)

    @property
    def num_episodes(self) -> int:
        return len(self._sidecar)

    def add(self, record: EpisodeRecord, metadata: Mapping[str, Any] | None = None) -> None:
        """Write one episode (frames + sidecar line); `record.spec.index` must be the next episode index."""
        if record.spec.index != self.num_episodes:
            raise RuntimeError(
                f"episode {record.spec.index} arrived but the dataset expects episode {self.num_episodes} next"
            )
        import datasets

        for frame in episode_frames(record, self.task, self._camera_keys):
            self.dataset.add_frame(frame)
        # one "Map" bar per saved episode would drown the caller's progress bar (LeRobot re-enables them on reads)
        datasets.disable_progress_bars()
        self.dataset.save_episode()
        self._sidecar.append(dict(metadata) if metadata is not None else record.metadata())
        atomic_write_text(self.root / EPISODES_FILE, "".join(json.dumps(row) + "\n" for row in self._sidecar))

    def checkpoint(self) -> None:
        """Make everything written so far readable and durable, then keep appending."""
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        self.dataset.finalize()
        write_checkpoint(self.root, self.num_episodes)
        self.dataset = LeRobotDataset.resume(repo_id=self.dataset.repo_id, root=self.root, video_backend=VIDEO_BACKEND)

    def abort(self) -> None:
        """Stop after an error: finalize (so LeRobot can read the files) but leave the last checkpoint as it is, since
        the interrupted episode may be half-recorded; a resume rolls back to that checkpoint."""
        self.dataset.finalize()

    def close(self, keep_checkpoint: bool = True) -> None:
        """Finalize (the dataset becomes readable by LeRobot); drop the checkpoint when the run is complete."""
        self.dataset.finalize()
        if keep_checkpoint:
            write_checkpoint(self.root, self.num_episodes)
        else:
            (self.root / CHECKPOINT_FILE).unlink(missing_ok=True)


def episode_frames(record: EpisodeRecord, task: str, camera_keys: Iterable[str] = ()) -> Iterable[dict[str, Any]]:
    """The `add_frame` dicts of one episode: exact dtypes, `(1,)` arrays for the scalar columns."""
    cameras = {key: record.images[key.removeprefix("observation.images.")] for key in camera_keys}
    for t in range(record.length):
        frame: dict[str, Any] = {
            "observation.state": record.state[t],
            "observation.environment_state": record.env_state[t],
            "action": record.action[t],
            REWARD: np.asarray([record.reward[t]], dtype=np.float32),
            DONE: np.asarray([record.done[t]], dtype=bool),
            SUCCESS: np.asarray([record.success[t]], dtype=bool),
            "task": task,
        }
        for key, frames in cameras.items():
            frame[key] = frames[t]
        yield frame
