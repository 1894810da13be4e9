"""`lerobot-awac export`: write a checkpoint as a folder in the Hub layout, with a model card of measured results.

    lerobot-awac export --policy.path=outputs/lift/checkpoints/last --output_dir=exports/lift
    lerobot-awac export --policy.path=outputs/lift --output_dir=exports/lift_actor --actor_only=true

Works offline. The folder is written under a temporary name next to `--output_dir`, loaded back and checked to pick
the checkpoint's actions, and only then renamed into place, so a failed export leaves an existing folder untouched.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import draccus
from safetensors.torch import load_file, save_file

from lerobot_awac.cli_errors import run_cli
from lerobot_awac.hub import folder as layout
from lerobot_awac.hub.card import render_card
from lerobot_awac.hub.checkpoint import Checkpoint, resolve_checkpoint
from lerobot_awac.hub.errors import HubError
from lerobot_awac.hub.facts import find_curve, find_eval_info, gather_facts
from lerobot_awac.hub.loading import verify_export
from lerobot_awac.policy.checks import CheckpointRefusedError, check_config_type, check_weights_dir

logger = logging.getLogger(__name__)

# Tensors an actor-only export keeps: the actor, and the update counter (a record of how long it trained).
ACTOR_PREFIX, COUNTER = "actor.", "num_updates"


@dataclass
class PolicyPath:
    # A checkpoint: <output_dir>/checkpoints/<step>/pretrained_model, <output_dir>/checkpoints/last, the training
    # output_dir (its newest checkpoint), or a folder with config.json + model.safetensors.
    path: str = ""


@dataclass
class ExportConfig:
    policy: PolicyPath = field(default_factory=PolicyPath)
    # Where the export goes; it must not exist yet (or be empty), unless --overwrite=true.
    output_dir: str = ""
    # Evaluation reported in the card; default: checkpoints/<step>/eval_info.json next to the checkpoint.
    eval_info: str | None = None
    # Learning-curve PNG; default: <training output_dir>/curve.png.
    curve: str | None = None
    # Weights of the actor only (deployment); config.json then says export_actor_only=true.
    actor_only: bool = False
    # Hub repo named in the card's usage lines (push sets it).
    repo_id: str | None = None
    # Card license when config.json names none.
    license: str = "apache-2.0"
    # Replace an existing export in output_dir (only once the new one is complete).
    overwrite: bool = False


def _check_destination(out: Path, ckpt: Checkpoint, overwrite: bool) -> None:
    src = ckpt.pretrained_dir
    if out.exists() and (out.resolve() == src or src.is_relative_to(out.resolve())):
        raise HubError(f"--output_dir={out} holds the checkpoint itself; export into a separate folder.")
    if not out.exists() or (out.is_dir() and not any(out.iterdir())):
        return
    if not overwrite:
        raise HubError(
            f"--output_dir={out} already exists: pass --overwrite=true to replace it, or choose a new folder."
        )
    if not (out / layout.CONFIG).is_file() or not (out / layout.CARD).is_file():
        raise HubError(
            f"--output_dir={out} is not a previous export (no {layout.CONFIG} + {layout.CARD}); --overwrite only "
            "replaces exports. Choose a new folder."
        )


def _exported_config(ckpt: Checkpoint, actor_only: bool) -> dict:
    config = json.loads((ckpt.pretrained_dir / layout.CONFIG).read_text())
    check_config_type(config.get("type"), str(ckpt.pretrained_dir / layout.CONFIG))
    if config.get("export_actor_only") and not actor_only:
        raise HubError(f"{ckpt.pretrained_dir} is an actor-only export (no critic head): pass --actor_only=true.")
    config["export_actor_only"] = actor_only
    return config


def _write_weights(src: Path, dst: Path, actor_only: bool) -> None:
    if not actor_only:
        shutil.copyfile(src, dst)
        return
    tensors = {k: v for k, v in load_file(src).items() if k.startswith(ACTOR_PREFIX) or k == COUNTER}
    save_file(tensors, dst, metadata={"format": "pt"})


def write_export(staging: Path, ckpt: Checkpoint, cfg: ExportConfig) -> None:
    """Every file of the export into the empty folder `staging`."""
    check_weights_dir(ckpt.pretrained_dir)
    config = _exported_config(ckpt, cfg.actor_only)
    eval_results = find_eval_info(ckpt, Path(cfg.eval_info) if cfg.eval_info else None)
    curve = find_curve(ckpt, Path(cfg.curve) if cfg.curve else None)
    facts = gather_facts(ckpt, config, eval_results, has_curve=curve is not None, repo_id=cfg.repo_id)

    (staging / layout.CONFIG).write_text(json.dumps(config, indent=4) + "\n")
    _write_weights(ckpt.pretrained_dir / layout.WEIGHTS, staging / layout.WEIGHTS, cfg.actor_only)
    for name in layout.processor_files(ckpt.pretrained_dir):
        shutil.copyfile(ckpt.pretrained_dir / name, staging / name)
    if (ckpt.pretrained_dir / layout.TRAIN_CONFIG).is_file():
        shutil.copyfile(ckpt.pretrained_dir / layout.TRAIN_CONFIG, staging / layout.TRAIN_CONFIG)
    if curve is not None:
        shutil.copyfile(curve, staging / layout.CURVE)
    (staging / layout.CARD).write_text(render_card(facts, cfg.license))


def _publish(staging: Path, out: Path) -> None:
    """Rename `staging` to `out`; an existing `out` is moved aside first and restored if the rename fails."""
    if not out.exists():
        os.rename(staging, out)
        return
    aside = out.with_name(f".{out.name}.replaced-{os.getpid()}")
    os.rename(out, aside)
    try:
        os.rename(staging, out)
    except BaseException:
        os.rename(aside, out)
        raise
    shutil.rmtree(aside)


def export_policy(cfg: ExportConfig) -> Path:
    """Export `cfg.policy.path` into `cfg.output_dir` (atomically) and return the folder."""
    if not cfg.output_dir:
        raise HubError("--output_dir is required: the folder to write the export into.")
    ckpt = resolve_checkpoint(cfg.policy.path)
    out = Path(cfg.output_dir).expanduser()
    _check_destination(out, ckpt, cfg.overwrite)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        write_export(staging, ckpt, cfg)
        verify_export(staging, ckpt.pretrained_dir)
        os.chmod(staging, 0o755)  # mkdtemp's 0700 would make a shared export unreadable to others
        if out.exists() and not any(out.iterdir()):
            out.rmdir()
        _publish(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    logger.info("exported %s -> %s (%s)", ckpt.pretrained_dir, out, ", ".join(layout.export_files(out)))
    return out


def main() -> None:
    """`lerobot-awac export`: parses draccus flags from sys.argv."""
    out = run_cli(
        lambda: export_policy(draccus.parse(ExportConfig)), "lerobot-awac export", (HubError, CheckpointRefusedError)
    )
    print(f"Exported to {out}")
