"""Everything a model card may state about a checkpoint, gathered from the files that recorded it.

Sources, in the order they are trusted: config.json (the policy), model.safetensors (its update counter),
train_config.json (how it was trained), the evaluation file (what was measured) and the dataset's own metadata.
A fact no file records stays None and the card leaves it out.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from safetensors import safe_open

from lerobot_awac.hub.checkpoint import Checkpoint
from lerobot_awac.hub.dataset_info import DatasetFacts, read_dataset_facts
from lerobot_awac.hub.errors import HubError
from lerobot_awac.hub.eval_info import EvalResults, read_eval_info
from lerobot_awac.hub.folder import TRAIN_CONFIG, WEIGHTS

EVAL_INFO, RUN_CURVE = "eval_info.json", "curve.png"  # what the trainer writes
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@dataclass(frozen=True)
class CardFacts:
    config: dict[str, Any]  # the exported config.json
    train_config: dict[str, Any] | None
    step: int | None  # training step of the checkpoint
    num_updates: int | None  # AWAC updates recorded in the weights
    eval: EvalResults | None
    dataset: DatasetFacts | None
    env_type: str | None
    task: str | None
    robot: str | None
    horizon: int | None  # episode length the run trained with, when set explicitly
    has_curve: bool
    repo_id: str | None  # where the card says to load it from, when known


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise HubError(f"cannot read {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise HubError(f"{path} is not a JSON object.")
    return data


def _num_updates(model_file: Path) -> int | None:
    with safe_open(model_file, framework="pt") as f:
        return int(f.get_tensor("num_updates")) if "num_updates" in f.keys() else None  # noqa: SIM118


def train_env(train_config: dict[str, Any] | None) -> dict[str, Any]:
    """The robosuite env a run trained in: stock train configs carry `type`, ours may not."""
    env = (train_config or {}).get("env")
    if not isinstance(env, dict):
        return {}
    if env.get("type") == "robosuite" or (env.get("type") is None and "robots" in env):
        return {
            "type": "robosuite",
            "task": env.get("task"),
            "robots": env.get("robots"),
            "horizon": env.get("horizon"),
        }
    return {"type": env.get("type"), "task": env.get("task")}


def find_eval_info(ckpt: Checkpoint, eval_info: Path | None) -> EvalResults | None:
    """`--eval_info`, else `checkpoints/<step>/eval_info.json` beside the checkpoint, else no results."""
    if eval_info is not None:
        if not Path(eval_info).is_file():
            raise HubError(f"--eval_info={eval_info} does not exist.")
        path = Path(eval_info)
    elif ckpt.step_dir is not None and (ckpt.step_dir / EVAL_INFO).is_file():
        path = ckpt.step_dir / EVAL_INFO
    else:
        return None
    results = read_eval_info(path)
    if results.step is not None and ckpt.step is not None and results.step != ckpt.step:
        raise HubError(
            f"{path} evaluates step {results.step}, but the checkpoint is step {ckpt.step}: its numbers would describe "
            "another policy. Pass --eval_info=<the eval_info.json of this checkpoint>, or export that step."
        )
    return results


def find_curve(ckpt: Checkpoint, curve: Path | None) -> Path | None:
    """`--curve`, else the run's `curve.png`; it must be a PNG."""
    if curve is None:
        default = ckpt.output_dir / RUN_CURVE if ckpt.output_dir is not None else None
        if default is None or not default.is_file():
            return None
        curve = default
    curve = Path(curve)
    if not curve.is_file():
        raise HubError(f"--curve={curve} does not exist.")
    with open(curve, "rb") as f:
        if f.read(len(PNG_MAGIC)) != PNG_MAGIC:
            raise HubError(f"{curve} is not a PNG image (the card embeds the learning curve as learning_curve.png).")
    return curve


def gather_facts(
    ckpt: Checkpoint,
    config: dict[str, Any],
    eval_results: EvalResults | None,
    has_curve: bool,
    repo_id: str | None = None,
) -> CardFacts:
    """The card's facts for `ckpt`, whose exported config.json is `config`."""
    train_path = ckpt.pretrained_dir / TRAIN_CONFIG
    train_config = _read_json(train_path) if train_path.is_file() else None
    dataset_cfg = (train_config or {}).get("dataset")
    dataset = read_dataset_facts(dataset_cfg) if isinstance(dataset_cfg, dict) and dataset_cfg.get("repo_id") else None
    env = train_env(train_config)
    if not env.get("task") and eval_results is not None:
        env = {"type": eval_results.env_type, "task": eval_results.task, "robots": eval_results.robot}
    robot = env.get("robots") or (dataset.robot_type if dataset is not None else None)
    return CardFacts(
        config=config,
        train_config=train_config,
        step=ckpt.step,
        num_updates=_num_updates(ckpt.pretrained_dir / WEIGHTS),
        eval=eval_results,
        dataset=dataset,
        env_type=env.get("type"),
        task=env.get("task"),
        robot=robot,
        horizon=env.get("horizon") if isinstance(env.get("horizon"), int) else None,
        has_curve=has_curve,
        repo_id=repo_id or config.get("repo_id"),
    )
