"""`lerobot-awac push` stops before any work when the upload cannot happen."""

from __future__ import annotations

import pytest
from huggingface_hub import constants

from lerobot_awac.hub.errors import HubError
from lerobot_awac.hub.export import PolicyPath
from lerobot_awac.hub.push import PushConfig, push_policy


def test_offline_mode_is_named_as_the_reason(monkeypatch, tmp_path):
    monkeypatch.setattr(constants, "HF_HUB_OFFLINE", True)  # what HF_HUB_OFFLINE=1 sets at import
    with pytest.raises(HubError, match="HF_HUB_OFFLINE is set"):
        push_policy(PushConfig(policy=PolicyPath(str(tmp_path)), repo_id="user/awac"))


@pytest.mark.parametrize("repo_id", ["", "awac", "user/", "a/b/c"])
def test_repo_id_must_be_user_slash_name(monkeypatch, tmp_path, repo_id):
    monkeypatch.setattr(constants, "HF_HUB_OFFLINE", False)
    with pytest.raises(HubError, match="must be `user/name`"):
        push_policy(PushConfig(policy=PolicyPath(str(tmp_path)), repo_id=repo_id))
