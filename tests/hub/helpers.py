"""A training run on disk, in the layout `lerobot-awac train` writes, built without training (for hub tests).

<run>/curve.png
<run>/checkpoints/000040/eval_info.json
<run>/checkpoints/000040/pretrained_model/   config.json, model.safetensors, processors, train_config.json
<run>/checkpoints/last -> 000040
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import torch

from lerobot_awac.envs.features import dataset_features
from lerobot_awac.hub.export import ExportConfig, PolicyPath, export_policy
from lerobot_awac.policy.configuration_awac import AWACConfig
from lerobot_awac.policy.modeling_awac import AWACPolicy
from lerobot_awac.policy.processor_awac import make_awac_pre_post_processors
from tests.policy.synthetic import awac_config

TASK, ROBOT, STEP = "Lift", "Panda", 40
STATE_DIM, ENV_DIM, ACTION_DIM = 9, 10, 7  # Lift / Panda (lerobot_awac.envs.features)
DATASET_REPO = "local/lift_demos"
SOURCES = ("expert", "expert", "noisy")  # per episode, as `lerobot-awac collect` records them
SUCCESSES = (True, True, False)
EPISODE_LENGTH = 5


def lift_config(**kw: Any) -> AWACConfig:
    return awac_config(
        STATE_DIM, ENV_DIM, ACTION_DIM, actor_hidden_dims=[32, 32], critic_hidden_dims=[32, 32], temperature=0.3, **kw
    )


def stats(config: AWACConfig, seed: int = 0) -> dict[str, dict[str, torch.Tensor]]:
    g = torch.Generator().manual_seed(seed)
    out = {}
    for key, ft in {**config.input_features, **config.output_features}.items():
        mean, std = torch.randn(*ft.shape, generator=g), torch.rand(*ft.shape, generator=g) + 0.5
        out[key] = {"mean": mean, "std": std, "min": mean - 2 * std, "max": mean + 2 * std}
    return out


def save_policy(path: Path, config: AWACConfig | None = None, seed: int = 0) -> AWACPolicy:
    """An AWAC policy with trained-looking weights (a few Polyak steps) and its processors, in `path`."""
    torch.manual_seed(seed)
    config = config or lift_config()
    policy = AWACPolicy(config)
    for _ in range(3):
        policy.update()
    with torch.no_grad():
        for p in policy.parameters():
            p.add_(0.01 * torch.randn_like(p))
    pre, post = make_awac_pre_post_processors(config, dataset_stats=stats(config, seed))
    policy.save_pretrained(path)
    pre.save_pretrained(path)
    post.save_pretrained(path)
    return policy.eval()


def png_bytes(width: int = 2, height: int = 2) -> bytes:
    """A tiny valid PNG (the trainer's curve.png stands in)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    raw = b"".join(b"\x00" + bytes([200, 30, 30] * width) for _ in range(height))
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def awac_eval_info(successes: tuple[bool, ...] = (True, False, True, True, False), step: int = STEP) -> dict:
    """eval_info.json as lerobot-awac train writes it."""
    rewards = [1.0 if s else 0.0 for s in successes]
    return {
        "overall": {
            "pc_success": 100.0 * sum(successes) / len(successes),
            "avg_sum_reward": float(np.mean(rewards)),
            "n_episodes": len(successes),
        },
        "per_episode": [
            {"episode_ix": i, "sum_reward": r, "success": s, "seed": 1000 + i}
            for i, (r, s) in enumerate(zip(rewards, successes, strict=True))
        ],
        "env": {"type": "robosuite", "task": TASK, "robots": ROBOT},
        "step": step,
        "env_steps": 1234,
        "phase": "online",
    }


def stock_eval_info(successes: tuple[bool, ...] = (True, False, False)) -> dict:
    """eval_info.json as stock lerobot-eval writes it (per_task/per_group/overall; no seeds, no env name)."""
    rewards = [float(s) for s in successes]
    overall = {
        "avg_sum_reward": float(np.mean(rewards)),
        "avg_max_reward": float(np.mean(rewards)),
        "pc_success": float(np.mean(successes) * 100),
        "n_episodes": len(successes),
        "eval_s": 3.2,
        "eval_ep_s": 1.1,
        "video_paths": [],
        "predicted_video_paths": [],
    }
    metrics = {"sum_rewards": rewards, "max_rewards": rewards, "successes": list(successes), "video_paths": []}
    return {
        "per_task": [{"task_group": "robosuite", "task_id": 0, "metrics": metrics}],
        "per_group": {"robosuite": {k: v for k, v in overall.items() if k not in ("eval_s", "eval_ep_s")}},
        "overall": overall,
    }


def write_dataset(root: Path) -> None:
    """A small Lift dataset in the shared layout, with the collector's per-episode sidecar."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset.create(
        DATASET_REPO, fps=20, features=dataset_features(TASK, ROBOT), root=root, robot_type=ROBOT, use_videos=False
    )
    rng = np.random.default_rng(0)
    for success in SUCCESSES:
        for t in range(EPISODE_LENGTH):
            last = t == EPISODE_LENGTH - 1
            ds.add_frame(
                {
                    "observation.state": rng.normal(size=STATE_DIM).astype(np.float32),
                    "observation.environment_state": rng.normal(size=ENV_DIM).astype(np.float32),
                    "action": rng.uniform(-1, 1, size=ACTION_DIM).astype(np.float32),
                    "next.reward": np.array([float(success and last)], dtype=np.float32),
                    "next.done": np.array([success and last]),
                    "next.success": np.array([success and last]),
                    "task": "lift the red cube",
                }
            )
        ds.save_episode()
    ds.finalize()
    rows = [
        {"episode_index": i, "source": src, "params": {}, "success": ok, "length": EPISODE_LENGTH}
        for i, (src, ok) in enumerate(zip(SOURCES, SUCCESSES, strict=True))
    ]
    (root / "meta" / "awac_episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))


def train_config(dataset_root: Path | None, output_dir: Path) -> dict:
    """train_config.json as lerobot-awac train writes it (an encoded AWACTrainConfig; env without `type`)."""
    return {
        "dataset": {"repo_id": DATASET_REPO, "root": str(dataset_root) if dataset_root else None, "episodes": None},
        "env": {"task": TASK, "robots": ROBOT, "horizon": None, "fps": 20},
        "policy": {"type": "awac", "batch_size": 256},
        "output_dir": str(output_dir),
        "seed": 7,
        "offline_steps": STEP,
        "online_steps": 0,
        "updates_per_env_step": 1.0,
        "batch_size": None,
    }


def make_run(
    root: Path,
    *,
    dataset_root: Path | None = None,
    eval_info: dict | None = None,
    curve: bool = True,
    step: int = STEP,
    config: AWACConfig | None = None,
) -> Path:
    """A training output_dir with one checkpoint (and `last`); returns the output_dir."""
    step_dir = root / "checkpoints" / f"{step:06d}"
    pretrained = step_dir / "pretrained_model"
    save_policy(pretrained, config)
    (pretrained / "train_config.json").write_text(json.dumps(train_config(dataset_root, root), indent=2))
    if eval_info is not None:
        (step_dir / "eval_info.json").write_text(json.dumps(eval_info, indent=2))
    (root / "checkpoints" / "last").symlink_to(step_dir.name)
    if curve:
        (root / "curve.png").write_bytes(png_bytes())
    return root


def export(policy_path: Path, out: Path, **kw: Any) -> Path:
    """`lerobot-awac export --policy.path=… --output_dir=…`, in process."""
    return export_policy(ExportConfig(policy=PolicyPath(str(policy_path)), output_dir=str(out), **kw))


def card_tables(card: str) -> dict[str, dict[str, str]]:
    """The `| key | value |` rows of a model card, by section (`## Title`)."""
    tables: dict[str, dict[str, str]] = {}
    section = ""
    for line in card.splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| ") and len(cells) == 2 and cells[0]:
            tables.setdefault(section, {})[cells[0]] = cells[1]
    return tables


def files_of(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def run_lerobot_awac(
    args: list[str], env: dict[str, str] | None = None, timeout: int = 240
) -> subprocess.CompletedProcess:
    """`lerobot-awac <args>` as a user runs it (the venv's console script)."""
    exe = Path(sys.executable).with_name("lerobot-awac")
    return subprocess.run(
        [str(exe), *args], env=env or dict(os.environ), capture_output=True, text=True, timeout=timeout
    )
