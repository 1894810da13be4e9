"""Demonstration data: scripted experts, suboptimal sources, the LeRobotDataset writer, `collect`, robomimic import.

Attributes load lazily, so `from lerobot_awac.data import read_episode_sources` (what a trainer needs) does not import
robosuite or the collection machinery.
"""

from importlib import import_module
from typing import Any

_EXPORTS = {
    "read_episode_sources": "lerobot_awac.data.writer",
    "EpisodeSource": "lerobot_awac.data.writer",
    "DemoWriter": "lerobot_awac.data.writer",
    "EXPERTS": "lerobot_awac.data.experts",
    "make_expert": "lerobot_awac.data.experts",
    "ScriptedExpert": "lerobot_awac.data.experts",
    "SOURCES": "lerobot_awac.data.sources",
    "SUBOPTIMAL_DEFAULT": "lerobot_awac.data.sources",
    "SourceParams": "lerobot_awac.data.sources",
    "make_source": "lerobot_awac.data.sources",
    "EpisodeSpec": "lerobot_awac.data.rollout",
    "EpisodeRecord": "lerobot_awac.data.rollout",
    "run_episode": "lerobot_awac.data.rollout",
    "CollectConfig": "lerobot_awac.data.collect",
    "collect": "lerobot_awac.data.collect",
    "ImportConfig": "lerobot_awac.data.robomimic",
    "import_robomimic": "lerobot_awac.data.robomimic",
    "DataError": "lerobot_awac.data.errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'lerobot_awac.data' has no attribute {name!r}")
    return getattr(import_module(_EXPORTS[name]), name)
