"""`lerobot-awac push`: upload an exported policy (or a checkpoint, exported on the fly) to the Hugging Face Hub.

    lerobot-awac push --policy.path=exports/lift --repo_id=user/awac_lift
    lerobot-awac push --policy.path=outputs/lift/checkpoints/last --repo_id=user/awac_lift --private=true

The token comes from huggingface_hub's usual places (HF_TOKEN, or `hf auth login`). The repo ends up holding exactly
the export's files: files left from an earlier push that the export no longer has are deleted in the same commit
(the repo's git history keeps them).
"""

from __future__ import annotations

import logging
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import draccus
from huggingface_hub import HfApi, constants, get_token
from huggingface_hub.errors import HfHubHTTPError

from lerobot_awac.cli_errors import run_cli
from lerobot_awac.hub import folder as layout
from lerobot_awac.hub.errors import HubError
from lerobot_awac.hub.export import ExportConfig, PolicyPath, export_policy
from lerobot_awac.hub.loading import load_policy, load_processors
from lerobot_awac.policy.checks import CheckpointRefusedError

logger = logging.getLogger(__name__)

NO_TOKEN = (
    "no Hugging Face token found: run `hf auth login` (it stores a token under $HF_HOME), or set HF_TOKEN to a token "
    "with write access from https://huggingface.co/settings/tokens."
)


@dataclass
class PushConfig:
    # An export folder (from `lerobot-awac export`), or a checkpoint, which is exported first.
    policy: PolicyPath = field(default_factory=PolicyPath)
    # The Hub model repo, `user/name` or `org/name`; created when it does not exist.
    repo_id: str = ""
    # Create the repo as private (an existing repo keeps its visibility).
    private: bool = False
    # Summary of the Hub commit.
    commit_message: str = "Upload AWAC policy with lerobot-awac push"
    # The next four apply when --policy.path is a checkpoint (see `lerobot-awac export --help`).
    # Evaluation for the card; default: checkpoints/<step>/eval_info.json next to the checkpoint.
    eval_info: str | None = None
    # Learning-curve PNG; default: <training output_dir>/curve.png.
    curve: str | None = None
    # Push the actor only (deployment); config.json then says export_actor_only=true.
    actor_only: bool = False
    # Card license when config.json names none.
    license: str = "apache-2.0"


def is_export(path: Path) -> bool:
    return all((path / name).is_file() for name in (layout.CONFIG, layout.WEIGHTS, layout.CARD))


def _check_target(cfg: PushConfig) -> str:
    """The token; fails before any work when the push cannot happen."""
    if constants.HF_HUB_OFFLINE:
        raise HubError("HF_HUB_OFFLINE is set, so nothing can be uploaded: unset it (or set HF_HUB_OFFLINE=0).")
    if cfg.repo_id.count("/") != 1 or not all(cfg.repo_id.split("/")):
        raise HubError(f"--repo_id={cfg.repo_id!r} must be `user/name` (or `org/name`).")
    token = get_token()
    if token is None:
        raise HubError(NO_TOKEN)
    return token


def upload_export(folder: Path, cfg: PushConfig, token: str) -> str:
    """Upload the export in `folder` to `cfg.repo_id`; returns the repo URL."""
    files = layout.check_export_folder(folder)
    if cfg.repo_id not in (folder / layout.CARD).read_text():
        logger.warning(
            "the card's usage lines do not name %s: export with --repo_id=%s to fix", cfg.repo_id, cfg.repo_id
        )
    policy = load_policy(folder)  # refuses what from_pretrained would refuse, before anything is uploaded
    load_processors(folder, policy.config)
    api = HfApi(token=token)
    try:
        repo_url = api.create_repo(cfg.repo_id, repo_type="model", private=cfg.private, exist_ok=True)
        commit = api.upload_folder(
            repo_id=cfg.repo_id,
            repo_type="model",
            folder_path=folder,
            allow_patterns=files,
            delete_patterns="*",
            commit_message=cfg.commit_message,
        )
    except HfHubHTTPError as exc:
        status = exc.response.status_code if exc.response is not None else None
        if status in (401, 403):
            raise HubError(
                f"the Hub refused the token for {cfg.repo_id} (HTTP {status}): use a token with write access to "
                f"{cfg.repo_id.split('/')[0]} (`hf auth login`, or HF_TOKEN)."
            ) from exc
        raise HubError(f"uploading {folder} to {cfg.repo_id} failed: {exc}") from exc
    logger.info("commit %s: %s", commit.oid, ", ".join(files))
    return str(repo_url)


def push_policy(cfg: PushConfig) -> str:
    """Push `cfg.policy.path` to `cfg.repo_id` and return the repo URL."""
    token = _check_target(cfg)
    path = Path(cfg.policy.path).expanduser()
    if path.is_dir() and is_export(path):
        return upload_export(path, cfg, token)
    with tempfile.TemporaryDirectory(prefix="lerobot-awac-push-") as tmp:
        export = ExportConfig(
            policy=cfg.policy,
            output_dir=str(Path(tmp) / "export"),
            eval_info=cfg.eval_info,
            curve=cfg.curve,
            actor_only=cfg.actor_only,
            repo_id=cfg.repo_id,
            license=cfg.license,
        )
        return upload_export(export_policy(export), cfg, token)


def main() -> None:
    """`lerobot-awac push`: parses draccus flags from sys.argv, then prints the repo URL."""
    url = run_cli(
        lambda: push_policy(draccus.parse(PushConfig)), "lerobot-awac push", (HubError, CheckpointRefusedError)
    )
    print(f"Pushed to {url}")
