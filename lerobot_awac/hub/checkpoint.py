"""Find the checkpoint behind `--policy.path`: a pretrained_model folder, a step folder, `last`, or a run folder.

    <output_dir>/curve.png                                     learning curve (lerobot-awac train)
    <output_dir>/checkpoints/<step>/eval_info.json             evaluation of that checkpoint, when one was made
    <output_dir>/checkpoints/<step>/pretrained_model/          config.json, model.safetensors, processors, train_config
    <output_dir>/checkpoints/last -> <step>

A `--policy.path` that names a run or its `checkpoints/` resolves to `last` (or the highest step).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from lerobot_awac.hub.errors import HubError

CHECKPOINTS, LAST, PRETRAINED = "checkpoints", "last", "pretrained_model"
CONFIG = "config.json"


@dataclass(frozen=True)
class Checkpoint:
    """Where one saved policy and the files around it live."""

    pretrained_dir: Path  # config.json + model.safetensors (+ processors, train_config.json)
    step_dir: Path | None  # checkpoints/<step>/, which holds eval_info.json
    output_dir: Path | None  # the training run, which holds curve.png
    step: int | None  # training step (updates) of the checkpoint, from the folder name


def _newest(checkpoints: Path) -> Path:
    """`checkpoints/last` when it exists, else the highest numbered step folder with a pretrained_model."""
    if (checkpoints / LAST / PRETRAINED / CONFIG).is_file():
        return checkpoints / LAST
    steps = [p for p in checkpoints.iterdir() if p.name.isdigit() and (p / PRETRAINED / CONFIG).is_file()]
    if not steps:
        raise HubError(
            f"{checkpoints} holds no checkpoint (no <step>/{PRETRAINED}/{CONFIG}); train first, or pass "
            f"--policy.path=<step folder>/{PRETRAINED}."
        )
    return max(steps, key=lambda p: int(p.name))


def resolve_checkpoint(path: str | Path) -> Checkpoint:
    """The checkpoint that `path` names; an output_dir or `checkpoints/` resolves to the newest one."""
    given = Path(path).expanduser()
    if not str(path) or not given.exists():
        raise HubError(
            f"--policy.path={path!r} does not exist: pass a checkpoint (<output_dir>/checkpoints/<step>/{PRETRAINED}, "
            f"<output_dir>/checkpoints/last, or the training output_dir)."
        )
    if (given / CONFIG).is_file():
        pretrained = given
    elif (given / PRETRAINED / CONFIG).is_file():
        pretrained = given / PRETRAINED
    elif given.name == CHECKPOINTS and given.is_dir():
        pretrained = _newest(given) / PRETRAINED
    elif (given / CHECKPOINTS).is_dir():
        pretrained = _newest(given / CHECKPOINTS) / PRETRAINED
    else:
        raise HubError(
            f"--policy.path={path} holds no policy: expected {CONFIG} + model.safetensors there, in "
            f"{given}/{PRETRAINED}, or a {CHECKPOINTS}/ folder of a training run."
        )
    pretrained = pretrained.resolve()  # follows `last`, so the step is the real one
    step_dir = pretrained.parent if pretrained.name == PRETRAINED else None
    in_run = step_dir is not None and step_dir.parent.name == CHECKPOINTS
    return Checkpoint(
        pretrained_dir=pretrained,
        step_dir=step_dir,
        output_dir=step_dir.parent.parent if in_run else None,
        step=int(step_dir.name) if in_run and step_dir.name.isdigit() else None,
    )
