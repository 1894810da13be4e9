"""Behaviour sources: the clean scripted expert and suboptimal variants of it.

AWAC's point is learning from mixed-quality data, so the suboptimal sources are made to *hurt imitation*: zero-mean
noise on a closed-loop expert does not (the expert corrects itself and behaviour cloning recovers its mean action),
so most sources here are biased: a persistent drift, detours to wrong goals, grasps that fail or are abandoned,
hesitation and backtracking, and undirected play. Every source is deterministic given its `np.random.Generator`.

A source is driven like an expert: `reset(rng)` before an episode, `act(raw_obs)` every step.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import numpy as np

from lerobot_awac.data.experts import make_expert
from lerobot_awac.data.experts.base import CLOSE, OPEN, Obs, ScriptedExpert, position_action


@dataclass
class SourceParams:
    """Knobs of the suboptimal sources (each source reads the ones it needs; all are recorded per episode)."""

    # gaussian: i.i.d. noise on every action dimension (zero-mean: BC averages it away; kept for comparison)
    sigma: float = 0.3
    # correlated: Ornstein-Uhlenbeck noise on the arm dims plus a constant drift drawn per episode
    ou_sigma: float = 0.2
    ou_correlation_steps: float = 20.0  # ~1 s at 20 Hz
    drift: float = 0.1  # norm of the per-episode constant position bias
    # detour: trips to random wrong goals in the workspace, sometimes never coming back
    detours: int = 3  # at most this many per episode
    detour_prob: float = 0.5  # chance of a detour at each phase change of the expert (first step included)
    detour_steps: int = 30  # mean length of one detour (steps)
    detour_abandon_prob: float = 0.3  # chance that a detour never comes back
    # failed_grasp: the grasp misses or the object is dropped
    fail_prob: float = 0.8  # per grasp, until `max_failures`
    max_failures: int = 2
    grasp_abandon_prob: float = 0.7  # after a failed grasp, give up for the rest of the episode
    # hesitant: slow, pausing, backtracking
    slowdown: float = 0.5  # scale of the expert's arm action
    pause_prob: float = 0.04  # per step
    pause_steps: int = 20  # mean pause length
    backtrack_prob: float = 0.03  # per step
    backtrack_steps: int = 10  # mean backtrack length
    # play: random waypoints around the object with random gripper toggles
    toggle_prob: float = 0.05  # per step


class Source(ABC):
    """One way of acting in a task; `name` + `params()` go into the dataset's per-episode metadata."""

    name: ClassVar[str]
    uses: ClassVar[tuple[str, ...]] = ()  # the SourceParams fields this source reads

    def __init__(self, task: str, horizon: int, params: SourceParams | None = None):
        self.task = task
        self.horizon = horizon
        self.knobs = params or SourceParams()
        self.expert: ScriptedExpert = make_expert(task)
        self.rng = np.random.default_rng(0)
        self.t = 0

    @classmethod
    def params_of(cls, knobs: SourceParams) -> dict[str, float]:
        """The knobs that shape this source's behaviour (recorded per episode)."""
        values = asdict(knobs)
        return {key: values[key] for key in cls.uses}

    def params(self) -> dict[str, float]:
        return self.params_of(self.knobs)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.t = 0
        self.expert.reset()
        self._reset()

    def _reset(self) -> None:  # noqa: B027 - optional per-episode state of a subclass
        """Draw this episode's random choices."""

    def act(self, obs: Obs) -> np.ndarray:
        action = np.clip(np.asarray(self._act(obs), dtype=np.float64), -1.0, 1.0)
        self.t += 1
        return action.astype(np.float32)

    @abstractmethod
    def _act(self, obs: Obs) -> np.ndarray: ...

    # ----------------------------------------------------------------------------------- helpers shared by sources
    def random_waypoint(self, obs: Obs, near_focus: float = 0.5) -> np.ndarray:
        """A gripper position in the task's workspace; with probability `near_focus` close above the object."""
        low, high = (np.asarray(corner, dtype=np.float64) for corner in self.expert.workspace)
        if self.rng.random() < near_focus:
            point = self.expert.focus(obs) + self.rng.uniform([-0.1, -0.1, 0.0], [0.1, 0.1, 0.15])
        else:
            point = self.rng.uniform(low, high)
        return np.clip(point, low, high)

    @staticmethod
    def move(obs: Obs, target: np.ndarray, gripper: float, speed: float = 1.0) -> np.ndarray:
        """Translate towards `target` holding orientation and gripper command."""
        pos = position_action(obs["robot0_eef_pos"], target, max_norm=speed)
        return np.concatenate([pos, np.zeros(3), [gripper]])


class ExpertSource(Source):
    """The clean scripted expert."""

    name = "expert"

    def _act(self, obs: Obs) -> np.ndarray:
        return self.expert.act(obs)


class GaussianNoiseSource(Source):
    """Expert + i.i.d. Gaussian noise on all 7 dims: zero-mean, so imitation mostly recovers the expert."""

    name = "gaussian"
    uses = ("sigma",)

    def _act(self, obs: Obs) -> np.ndarray:
        return self.expert.act(obs) + self.rng.normal(0.0, self.knobs.sigma, size=7)


class CorrelatedNoiseSource(Source):
    """Expert + Ornstein-Uhlenbeck noise (about a second of memory) + a constant per-episode drift.

    The drift is a bias the closed-loop expert only partly corrects, so grasps land off-centre and actions are shifted
    on average: exactly what behaviour cloning copies.
    """

    name = "correlated"
    uses = ("ou_sigma", "ou_correlation_steps", "drift")

    def _reset(self) -> None:
        self._noise = np.zeros(6)
        direction = self.rng.normal(size=3)
        self._drift = np.concatenate([self.knobs.drift * direction / np.linalg.norm(direction), np.zeros(3)])

    def _act(self, obs: Obs) -> np.ndarray:
        theta = 1.0 / max(self.knobs.ou_correlation_steps, 1.0)
        self._noise += -theta * self._noise + self.knobs.ou_sigma * np.sqrt(2 * theta) * self.rng.normal(size=6)
        action = self.expert.act(obs)
        action[:6] += self._noise + self._drift
        return action


class DetourSource(Source):
    """Expert interrupted by trips to wrong goals (random points in the workspace), holding whatever it holds.

    Detours start at the expert's phase changes (after a grasp, it carries the object off to the wrong place), so
    they hit every task whatever its length; each one never comes back with probability `detour_abandon_prob`.
    """

    name = "detour"
    uses = ("detours", "detour_prob", "detour_steps", "detour_abandon_prob")

    def _reset(self) -> None:
        self._left = self.knobs.detours
        self._until = -1
        self._goal: np.ndarray | None = None
        self._gripper = OPEN
        self._phase = ""

    def _act(self, obs: Obs) -> np.ndarray:
        expert_action = self.expert.act(obs)  # keeps the expert's phase machine in step with the scene
        phase_changed, self._phase = self.expert.phase != self._phase, self.expert.phase
        if phase_changed and self._left > 0 and self.t >= self._until and self.rng.random() < self.knobs.detour_prob:
            self._left -= 1
            forever = self.rng.random() < self.knobs.detour_abandon_prob
            self._until = self.horizon if forever else self.t + 1 + int(self.rng.exponential(self.knobs.detour_steps))
            self._goal = self.random_waypoint(obs)
            self._gripper = float(np.sign(expert_action[6]) or OPEN)
        if self.t < self._until and self._goal is not None:
            if np.linalg.norm(self._goal - np.asarray(obs["robot0_eef_pos"])) < 0.01:
                self._goal = self.random_waypoint(obs)  # wander on to the next wrong goal
            return self.move(obs, self._goal, self._gripper, speed=0.8)
        return expert_action


class FailedGraspSource(Source):
    """Grasps that miss (the hand slides off while closing) or let go right after closing; often abandoned after."""

    name = "failed_grasp"
    uses = ("fail_prob", "max_failures", "grasp_abandon_prob")

    def _reset(self) -> None:
        self._failures = 0
        self._mode: str | None = None  # "miss" | "drop" while a failure is being staged
        self._mode_steps = self._held = self._opened = 0
        self._drop_after = 0
        self._anchor = np.zeros(3)
        self._offset = np.zeros(3)
        self._abandoned = False
        self._goal: np.ndarray | None = None
        self._last_phase = ""

    def _act(self, obs: Obs) -> np.ndarray:
        phase_before = self.expert.phase
        action = self.expert.act(obs)
        eef = np.asarray(obs["robot0_eef_pos"], dtype=np.float64)
        if self._abandoned:  # give up: lift away and drift between wrong goals, fingers open
            if self._goal is None or np.linalg.norm(self._goal - eef) < 0.01:
                self._goal = self.random_waypoint(obs, near_focus=0.2)
            return self.move(obs, self._goal, OPEN, speed=0.6)
        entering_grasp = phase_before == self.expert.grasp_phase and self._last_phase != phase_before
        self._last_phase = phase_before
        if entering_grasp and self._mode is None and self._failures < self.knobs.max_failures:
            if self.rng.random() < self.knobs.fail_prob:
                self._mode = "miss" if self.rng.random() < 0.5 else "drop"
                self._mode_steps = self._held = self._opened = 0
                self._drop_after = int(self.rng.integers(1, 3))  # let go at once: Lift already succeeds 2 cm up
                direction = self.rng.normal(size=3) * [1.0, 1.0, 0.3]
                self._offset = 0.05 * direction / np.linalg.norm(direction) + [0.0, 0.0, 0.02]
                self._anchor = eef.copy()
        if self._mode is None:
            return action
        self._mode_steps += 1
        if self._mode == "miss":
            # slide off the object while the fingers close, so they shut on air
            if self._mode_steps > 12:
                return self._failed()
            target = self._anchor + self._offset * min(1.0, self._mode_steps / 4)
            return self.move(obs, target, CLOSE if self._mode_steps > 3 else OPEN)
        # drop: let the grasp take, then open the hand as the lift starts
        if self.expert.phase in self.expert.holding_phases:
            self._held += 1
        elif self._held == 0:
            if self._mode_steps > 40:
                self._mode = None  # the grasp never took: nothing to drop
            return action
        if self._held >= self._drop_after:
            self._opened += 1
            action[6] = OPEN
            if self._opened >= 8:
                return self._failed()
        return action

    def _failed(self) -> np.ndarray:
        self._failures += 1
        self._mode = None
        self._abandoned = self.rng.random() < self.knobs.grasp_abandon_prob
        self.expert.retry()
        return np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0, OPEN])


class HesitantSource(Source):
    """The expert, slowed down, with random pauses and stretches of backtracking: long, wavering episodes."""

    name = "hesitant"
    uses = ("slowdown", "pause_prob", "pause_steps", "backtrack_prob", "backtrack_steps")

    def _reset(self) -> None:
        self._pause_until = -1
        self._back_until = -1
        self._back_action = np.zeros(7)

    def _act(self, obs: Obs) -> np.ndarray:
        k = self.knobs
        if self.t < self._pause_until:  # frozen: no motion, the gripper command held
            return np.concatenate([np.zeros(6), [self._back_action[6] or OPEN]])
        if self.t < self._back_until:
            return self._back_action
        action = self.expert.act(obs)
        action[:6] *= k.slowdown
        draw = self.rng.random()
        if draw < k.pause_prob:
            self._pause_until = self.t + 1 + int(self.rng.exponential(k.pause_steps))
            self._back_action = np.concatenate([np.zeros(6), action[6:]])
        elif draw < k.pause_prob + k.backtrack_prob:
            self._back_until = self.t + 1 + int(self.rng.exponential(k.backtrack_steps))
            self._back_action = np.concatenate([-action[:3] / max(k.slowdown, 1e-3) * 0.5, np.zeros(3), action[6:]])
        return action


class PlaySource(Source):
    """Undirected play: random waypoints (often around the object) and random gripper toggles; no task intent."""

    name = "play"
    uses = ("toggle_prob",)

    def _reset(self) -> None:
        self._goal: np.ndarray | None = None
        self._gripper = OPEN
        self._speed = 1.0

    def _act(self, obs: Obs) -> np.ndarray:
        eef = np.asarray(obs["robot0_eef_pos"], dtype=np.float64)
        if self._goal is None or np.linalg.norm(self._goal - eef) < 0.01 or self.rng.random() < 0.02:
            self._goal = self.random_waypoint(obs, near_focus=0.6)
            self._speed = float(self.rng.uniform(0.3, 1.0))
        if self.rng.random() < self.knobs.toggle_prob:
            self._gripper = -self._gripper
        action = self.move(obs, self._goal, self._gripper, speed=self._speed)
        action[3:6] = self.rng.normal(0.0, 0.1, size=3)  # a little wrist wobble
        return action


SOURCES: dict[str, type[Source]] = {
    cls.name: cls
    for cls in (
        ExpertSource,
        GaussianNoiseSource,
        CorrelatedNoiseSource,
        DetourSource,
        FailedGraspSource,
        HesitantSource,
        PlaySource,
    )
}
SUBOPTIMAL_DEFAULT = ("correlated", "detour", "failed_grasp", "hesitant", "play")


def make_source(name: str, task: str, horizon: int, params: SourceParams | None = None) -> Source:
    """Build source `name` for `task`, or a ValueError listing the available sources."""
    if name not in SOURCES:
        raise ValueError(f"unknown source {name!r}: choose from {sorted(SOURCES)} (e.g. --suboptimal.sources=[detour])")
    return SOURCES[name](task, horizon, params)


def describe(source: Source) -> dict[str, Any]:
    """{"source": name, "params": {...}} as recorded per episode."""
    return {"source": source.name, "params": source.params()}
