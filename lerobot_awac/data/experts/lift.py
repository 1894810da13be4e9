"""Lift: grasp the cube from above with the fingers square to its faces, then raise it."""

from __future__ import annotations

import numpy as np

from lerobot_awac.data.experts.base import (
    CLOSE,
    Obs,
    ScriptedExpert,
    finger_is_empty,
    grasp_yaw,
    gripper_rotation,
    top_down_rotation,
    yaw_of,
)

HOVER = 0.06  # approach height above the cube centre (m)
LIFT_HEIGHT = 0.10  # how far to raise the cube; success needs only 4 cm, the margin absorbs noise


class LiftExpert(ScriptedExpert):
    task = "Lift"
    phases = ("approach", "descend", "grasp", "lift")
    holding_phases = ("lift",)
    workspace = ((-0.2, -0.2, 0.83), (0.2, 0.2, 1.1))

    def focus(self, obs: Obs) -> np.ndarray:
        return np.asarray(obs["cube_pos"], dtype=np.float64)

    def _reset(self) -> None:
        self._cube_rest_z: float | None = None

    def _act(self, obs: Obs) -> np.ndarray:
        cube = np.asarray(obs["cube_pos"], dtype=np.float64)
        eef = np.asarray(obs["robot0_eef_pos"], dtype=np.float64)
        if self._cube_rest_z is None:
            self._cube_rest_z = float(cube[2])
        rot = top_down_rotation(grasp_yaw(obs["cube_quat"], yaw_of(gripper_rotation(obs))))
        action = self.pick(obs, cube, rot, HOVER)
        if action is not None:
            return action
        # lift: carry the cube straight up; start over if it slipped out
        if np.linalg.norm(cube - eef) > 0.04 or finger_is_empty(obs):
            return self.start_over(obs, rot)
        target = np.array([cube[0], cube[1], self._cube_rest_z + LIFT_HEIGHT])
        return self.servo(obs, target, rot, CLOSE)
