"""The files of an exported policy folder (the Hub layout), shared by `export` (writing) and `push` (checking).

    config.json                 "type": "awac" (and export_actor_only)
    model.safetensors           actor + critic head, or the actor alone
    policy_preprocessor.json    + the *.safetensors state files its steps name (normaliser stats)
    policy_postprocessor.json   + the *.safetensors state files its steps name
    README.md                   the model card
    train_config.json           when the checkpoint has one
    learning_curve.png          when the run drew one

Nothing else: an export folder with other files is not uploaded.
"""

from __future__ import annotations

import json
from pathlib import Path

from lerobot_awac.hub.errors import HubError

CONFIG, WEIGHTS, CARD = "config.json", "model.safetensors", "README.md"
TRAIN_CONFIG, CURVE = "train_config.json", "learning_curve.png"
PROCESSORS = ("policy_preprocessor.json", "policy_postprocessor.json")


def processor_files(folder: Path) -> list[str]:
    """The two processor configs and the state files they name; each state file must be a local .safetensors."""
    files: list[str] = []
    for name in PROCESSORS:
        path = folder / name
        if not path.is_file():
            raise HubError(
                f"{folder} has no {name}: the policy cannot be evaluated without its processors. Save them next to "
                "the weights (preprocessor.save_pretrained(dir); postprocessor.save_pretrained(dir)), as lerobot-train "
                "and lerobot-awac train do."
            )
        files.append(name)
        for step in json.loads(path.read_text()).get("steps", []):
            state = step.get("state_file")
            if state is None:
                continue
            if Path(state).name != state or not state.endswith(".safetensors"):
                raise HubError(f"{path} names the state file {state!r}; only .safetensors files in {folder} load.")
            if not (folder / state).is_file():
                raise HubError(f"{path} names {state}, which is missing from {folder}.")
            files.append(state)
    return files


def export_files(folder: Path) -> list[str]:
    """What an export in `folder` consists of (the optional files only when present)."""
    required = [CONFIG, WEIGHTS, CARD]
    missing = [name for name in required if not (folder / name).is_file()]
    if missing:
        raise HubError(
            f"{folder} is not an exported policy: {', '.join(missing)} missing. Write one with "
            f"`lerobot-awac export --policy.path=<checkpoint> --output_dir={folder}`."
        )
    optional = [name for name in (TRAIN_CONFIG, CURVE) if (folder / name).is_file()]
    return sorted(required + processor_files(folder) + optional)


def check_export_folder(folder: Path) -> list[str]:
    """The export's files; anything else in the folder (a pickle, a stray log) is refused rather than uploaded."""
    files = export_files(folder)
    present = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if not p.is_dir()}
    extra = sorted(present - set(files))
    if extra:
        raise HubError(
            f"{folder} holds files that are not part of an export: {', '.join(extra)}. Remove them, or export again "
            "into an empty folder."
        )
    return files
