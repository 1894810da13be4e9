"""`lerobot-awac push` for real: huggingface_hub uploads to a local Hub endpoint, and the files arrive byte for byte.

The Hub is unreachable from test machines, so `LocalHub` (tests/hub/local_hub.py) serves the Hub API on 127.0.0.1 and
the CLI runs in a subprocess with HF_ENDPOINT pointing at it; nothing of lerobot_awac or huggingface_hub is faked.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from tests.hub.helpers import export, files_of, run_lerobot_awac
from tests.hub.local_hub import LocalHub

pytestmark = pytest.mark.slow

TOKEN = "hf_local_test_token"
REPO = "user/awac_lift"
CLIENT_ENV_DROP = ("HF_HUB_OFFLINE", "HF_TOKEN", "HUGGING_FACE_HUB_TOKEN", "HF_HUB_DISABLE_XET", "HF_ENDPOINT")

# Runs the pushed card's own usage code (which loads by repo id from the Hub) and compares its action with the local
# export's; then tries repos that are not safetensors AWAC policies.
LOAD_FROM_HUB = """
import json, sys, torch
from lerobot.policies.factory import make_pre_post_processors
from lerobot_awac.policy.checks import CheckpointRefusedError
from lerobot_awac.policy.modeling_awac import AWACPolicy

card_code, local, pickled, other_type = sys.argv[1:]
g = torch.Generator().manual_seed(0)
observation = {"observation.state": torch.randn(4, 9, generator=g),
               "observation.environment_state": torch.randn(4, 10, generator=g)}
namespace = {"observation": observation}
exec(card_code, namespace)  # registers what it needs itself (import lerobot_policy_awac)
mine = AWACPolicy.from_pretrained(local)
pre, post = make_pre_post_processors(mine.config, pretrained_path=local)
results = {"identical": torch.equal(namespace["action"], post(mine.select_action(pre(observation))))}
for name, repo in (("pickled", pickled), ("other_type", other_type)):
    try:
        AWACPolicy.from_pretrained(repo)
        results[name] = "loaded"
    except (CheckpointRefusedError, FileNotFoundError) as exc:
        results[name] = str(exc)
print("RESULTS " + json.dumps(results))
"""


def _client_env(hub: LocalHub, tmp_path, token: str | None = TOKEN, xet: bool = False) -> dict[str, str]:
    """A user's shell pointed at the local Hub: its own empty HF_HOME, the token (or none) in HF_TOKEN."""
    env = {k: v for k, v in os.environ.items() if k not in CLIENT_ENV_DROP}
    env.update(HF_ENDPOINT=hub.url, HF_HOME=str(tmp_path / "hf_home"), HF_HUB_DISABLE_TELEMETRY="1")
    env.update(NO_PROXY="127.0.0.1", no_proxy="127.0.0.1")
    if token is not None:
        env["HF_TOKEN"] = token
    if not xet:  # the local Hub speaks LFS, not Xet's CAS protocol (see local_hub.py)
        env["HF_HUB_DISABLE_XET"] = "1"
    return env


def _pushed(hub: LocalHub, repo_id: str = REPO) -> dict[str, bytes]:
    return {path: data for path, data in hub.repos[repo_id].files.items() if path != ".gitattributes"}


def test_export_then_push_delivers_the_folder_byte_for_byte(run_dir, tmp_path):
    out = tmp_path / "export"
    result = run_lerobot_awac(["export", f"--policy.path={run_dir}", f"--output_dir={out}", f"--repo_id={REPO}"])
    assert result.returncode == 0, result.stderr[-3000:]
    assert f"Exported to {out}" in result.stdout
    with LocalHub(token=TOKEN, lfs=True) as hub:
        env = _client_env(hub, tmp_path)
        result = run_lerobot_awac(["push", f"--policy.path={out}", f"--repo_id={REPO}", "--private=true"], env=env)
        assert result.returncode == 0, result.stderr[-3000:]
        assert f"Pushed to {hub.url}/{REPO}" in result.stdout
        assert _pushed(hub) == files_of(out)
        repo = hub.repos[REPO]
        assert repo.private
        assert {"model.safetensors", "learning_curve.png"} <= repo.lfs_paths  # went through the LFS upload
        assert "README.md" not in repo.lfs_paths and "config.json" not in repo.lfs_paths
        assert hub.validated_metadata and hub.validated_metadata[0]["library_name"] == "lerobot"
        assert hub.unhandled == []

        # Load it back by repo id with the card's own code; refusals for repos that are not safetensors AWAC.
        config = (out / "config.json").read_bytes()
        hub.add_repo("user/pickled", {"config.json": config, "pytorch_model.bin": b"\x80\x04pickle"})
        other = json.dumps({**json.loads(config), "type": "act"}).encode()
        hub.add_repo("user/act", {"config.json": other, "model.safetensors": (out / "model.safetensors").read_bytes()})
        card_code = re.search(r"```python\n(.*?)```", _pushed(hub)["README.md"].decode(), re.DOTALL).group(1)
        assert f'from_pretrained("{REPO}")' in card_code
        cmd = [sys.executable, "-c", LOAD_FROM_HUB, card_code, str(out), "user/pickled", "user/act"]
        loaded = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=240)
        assert loaded.returncode == 0, loaded.stderr[-3000:]
        results = json.loads(loaded.stdout.split("RESULTS ", 1)[1])
        assert results["identical"] is True
        assert "AWAC loads only model.safetensors" in results["pickled"]
        assert "has type 'act', not 'awac'" in results["other_type"]
        assert hub.unhandled == []


def test_push_of_a_checkpoint_exports_it_and_mirrors_the_repo(run_dir, tmp_path):
    """The default hf_xet pipeline (the Hub answers "regular" here); stale files of an earlier push are deleted."""
    reference = export(run_dir, tmp_path / "reference", repo_id=REPO)
    with LocalHub(token=TOKEN, lfs=False) as hub:
        hub.add_repo(REPO, {"pytorch_model.bin": b"an old pickle", "README.md": b"old card"})
        env = _client_env(hub, tmp_path, xet=True)
        result = run_lerobot_awac(["push", f"--policy.path={run_dir}", f"--repo_id={REPO}"], env=env)
        assert result.returncode == 0, result.stderr[-3000:]
        assert _pushed(hub) == files_of(reference)
        assert f'AWACPolicy.from_pretrained("{REPO}")' in _pushed(hub)["README.md"].decode()
        assert hub.unhandled == []


def test_push_without_a_token_says_how_to_get_one(exported_once, tmp_path):
    with LocalHub(token=TOKEN) as hub:
        env = _client_env(hub, tmp_path, token=None)
        result = run_lerobot_awac(["push", f"--policy.path={exported_once}", f"--repo_id={REPO}"], env=env)
        assert result.returncode == 1
        assert "lerobot-awac push: no Hugging Face token found: run `hf auth login`" in result.stderr
        assert "set HF_TOKEN" in result.stderr.splitlines()[-1]
        assert hub.requests == []


def test_push_with_a_refused_token_names_the_repo(exported_once, tmp_path):
    with LocalHub(token=TOKEN) as hub:
        env = _client_env(hub, tmp_path, token="hf_wrong")
        result = run_lerobot_awac(["push", f"--policy.path={exported_once}", f"--repo_id={REPO}"], env=env)
        assert result.returncode == 1
        assert f"lerobot-awac push: the Hub refused the token for {REPO} (HTTP 401)" in result.stderr
        assert REPO not in hub.repos


@pytest.fixture
def exported_once(run_dir, tmp_path):
    return export(run_dir, tmp_path / "export")
