"""Atomic checkpoints in LeRobot's layout, with everything `--resume=true` needs.

    <output_dir>/checkpoints/<updates:09d>/pretrained_model/   config.json, model.safetensors, processors,
                                                               train_config.json  (from_pretrained, lerobot-eval)
    <output_dir>/checkpoints/<updates:09d>/training_state/     optimizer, RNG, counters, online buffer, curve
    <output_dir>/checkpoints/<updates:09d>/eval_info.json      the evaluation made at this checkpoint, if any
    <output_dir>/checkpoints/last -> <updates:09d>

A checkpoint is written into a hidden temporary folder and renamed into place, and `last` is swapped atomically,
so a kill at any moment leaves the previous checkpoint intact.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import torch
from lerobot.optim.optimizers import load_optimizer_state, save_optimizer_state
from lerobot.processor import PolicyProcessorPipeline
from lerobot.utils.random_utils import load_rng_state, save_rng_state
from safetensors.torch import load_file, save_file

from lerobot_awac.policy.modeling_awac import AWACPolicy
from lerobot_awac.train.buffer import ReplayBuffer

CHECKPOINTS, LAST = "checkpoints", "last"
PRETRAINED, STATE = "pretrained_model", "training_state"
COUNTERS, BUFFER, CURVE = "counters.json", "online_buffer.safetensors", "curve.json"
TRAIN_CONFIG = "train_config.json"


def write_json_atomic(data: Any, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)


def last_checkpoint(output_dir: Path) -> Path | None:
    link = Path(output_dir) / CHECKPOINTS / LAST
    return link.resolve() if link.exists() else None


def save_checkpoint(
    output_dir: Path,
    policy: AWACPolicy,
    preprocessor: PolicyProcessorPipeline,
    postprocessor: PolicyProcessorPipeline,
    optimizer: torch.optim.Optimizer,
    buffer: ReplayBuffer,
    counters: dict[str, Any],
    curve: list[dict[str, Any]],
    train_config: dict[str, Any],
    eval_info: dict[str, Any] | None = None,
) -> Path:
    """Write checkpoint `counters["updates"]` atomically and point `last` at it."""
    root = Path(output_dir) / CHECKPOINTS
    root.mkdir(parents=True, exist_ok=True)
    final = root / f"{counters['updates']:09d}"
    tmp = root / f".tmp-{final.name}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)

    pretrained = tmp / PRETRAINED
    policy.save_pretrained(pretrained)
    preprocessor.save_pretrained(pretrained)
    postprocessor.save_pretrained(pretrained)
    (pretrained / TRAIN_CONFIG).write_text(json.dumps(train_config, indent=2))
    state = tmp / STATE
    state.mkdir()
    save_optimizer_state(optimizer, state)
    save_rng_state(state)
    save_file(buffer.online_state_dict(), state / BUFFER)
    (state / COUNTERS).write_text(json.dumps(counters, indent=2))
    (state / CURVE).write_text(json.dumps(curve))
    if eval_info is not None:
        (tmp / "eval_info.json").write_text(json.dumps(eval_info, indent=2))

    if final.exists():  # re-saving the same step after a resume: keep the old one until the new one is in place
        stale = root / f".stale-{final.name}-{os.getpid()}"
        os.replace(final, stale)
        os.replace(tmp, final)
        shutil.rmtree(stale, ignore_errors=True)
    else:
        os.replace(tmp, final)
    link_tmp = root / f".{LAST}-{os.getpid()}"
    link_tmp.unlink(missing_ok=True)
    link_tmp.symlink_to(final.name)
    os.replace(link_tmp, root / LAST)
    return final


def load_training_state(
    checkpoint: Path, optimizer: torch.optim.Optimizer, buffer: ReplayBuffer
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Restore optimizer, RNG and online buffer from `checkpoint`; returns (counters, curve)."""
    state = checkpoint / STATE
    load_optimizer_state(optimizer, state)
    buffer.load_online_state_dict(load_file(state / BUFFER))
    load_rng_state(state)
    return json.loads((state / COUNTERS).read_text()), json.loads((state / CURVE).read_text())
