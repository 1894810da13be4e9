"""robosuite 1.5.1 + MuJoCo 3.9 compatibility: let every supported robot's model compile.

MuJoCo 3.9 refuses meshes whose volume is too small ("mesh volume is too small: robot0_head_1 ... Try setting inertia
to shell"); Sawyer's head meshes trip it, so `robosuite.make(..., robots="Sawyer")` fails. Those meshes only feed
visual geoms (group 1), which robosuite's scene compiler (`inertiagrouprange="0 0"`) already excludes from body
inertia, and the bodies carrying them declare explicit inertials; computing their inertia as a shell changes no
dynamics. robosuite compiles each robot model on its own first (`RobotModel.set_mujoco_model`), so the fix goes there,
on the robot's XML tree, and the scene built from that tree inherits it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

_PATCH_FLAG = "_lerobot_awac_shell_inertia"


def shell_inertia_for_visual_meshes(root: ET.Element) -> int:
    """Mark meshes used only by visual (non-zero group) geoms `inertia="shell"`, in place; return how many."""
    used_by_group0: set[str] = set()
    used_by_visual: set[str] = set()
    for geom in root.iter("geom"):
        mesh = geom.get("mesh")
        if mesh is not None:
            (used_by_group0 if geom.get("group", "0") == "0" else used_by_visual).add(mesh)
    visual_only = used_by_visual - used_by_group0
    changed = 0
    for mesh in root.iter("mesh"):
        if mesh.get("name") in visual_only and mesh.get("inertia") is None:
            mesh.set("inertia", "shell")
            changed += 1
    return changed


def install_mesh_inertia_fix() -> None:
    """Apply `shell_inertia_for_visual_meshes` before robosuite compiles any robot model (idempotent)."""
    from robosuite.models.robots.robot_model import RobotModel

    original = RobotModel.set_mujoco_model
    if getattr(original, _PATCH_FLAG, False):
        return

    def set_mujoco_model(self: RobotModel, mujoco_model=None):  # noqa: ANN001 - robosuite's own signature
        if mujoco_model is None:
            shell_inertia_for_visual_meshes(self.root)
        return original(self, mujoco_model)

    setattr(set_mujoco_model, _PATCH_FLAG, True)
    RobotModel.set_mujoco_model = set_mujoco_model
