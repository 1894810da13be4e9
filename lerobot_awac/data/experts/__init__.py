"""Scripted experts, one per task, reading robosuite's raw low-dim observation."""

from __future__ import annotations

from lerobot_awac.data.experts.base import ScriptedExpert
from lerobot_awac.data.experts.door import DoorExpert
from lerobot_awac.data.experts.lift import LiftExpert
from lerobot_awac.data.experts.pick_place_can import PickPlaceCanExpert
from lerobot_awac.data.experts.stack import StackExpert

EXPERTS: dict[str, type[ScriptedExpert]] = {
    cls.task: cls for cls in (LiftExpert, PickPlaceCanExpert, DoorExpert, StackExpert)
}


def make_expert(task: str) -> ScriptedExpert:
    """A fresh scripted expert for `task`, or a ValueError naming the tasks that have one."""
    if task not in EXPERTS:
        raise ValueError(f"no scripted expert for task {task!r}: experts exist for {sorted(EXPERTS)}")
    return EXPERTS[task]()


__all__ = ["EXPERTS", "ScriptedExpert", "make_expert"]
