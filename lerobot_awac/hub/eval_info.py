"""Read an evaluation file (`eval_info.json` of lerobot-awac train or stock lerobot-eval) into the card's numbers.

Only what the file measured is kept; a file whose numbers contradict each other is refused rather than reported.

    lerobot-awac train:  {"overall": {pc_success, avg_sum_reward, n_episodes}, "per_episode": [{episode_ix, sum_reward,
                          success, seed}], "env": {type, task, robots}, "step", "env_steps"}
    lerobot-eval:        {"overall": {...}, "per_task": [{task_group, task_id, metrics: {successes, sum_rewards}}],
                          "per_group": {...}}     (no seeds, no env name)
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lerobot_awac.hub.errors import HubError


@dataclass(frozen=True)
class EvalResults:
    """The measured results of one evaluation, as the file states them."""

    path: Path
    producer: str  # "lerobot-awac train" or "lerobot-eval"
    n_episodes: int
    n_successes: int | None  # from per-episode results, when the file has them
    pc_success: float  # percent
    avg_sum_reward: float | None
    seeds: tuple[int, ...] | None  # env seeds of the episodes, in episode order
    step: int | None  # training step of the evaluated checkpoint
    env_steps: int | None
    phase: str | None  # "offline" / "online" (lerobot-awac train)
    env_type: str | None
    task: str | None
    robot: str | None


def _number(value: Any) -> float | None:
    """A finite number, else None (JSON NaN, a missing key or a bool is not a measurement)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return None
    return float(value)


def _int(value: Any) -> int | None:
    return int(value) if isinstance(value, int) and not isinstance(value, bool) else None


def _successes(info: dict[str, Any]) -> list[bool] | None:
    """Per-episode success flags: ours are under per_episode, lerobot-eval's under per_task[*].metrics."""
    if isinstance(info.get("per_episode"), list):
        return [bool(ep["success"]) for ep in info["per_episode"]]
    if isinstance(info.get("per_task"), list):
        return [bool(s) for task in info["per_task"] for s in task.get("metrics", {}).get("successes", [])]
    return None


def _seeds(info: dict[str, Any]) -> tuple[int, ...] | None:
    episodes = info.get("per_episode")
    if not isinstance(episodes, list) or not episodes:
        return None
    seeds = [ep.get("seed") for ep in episodes]
    return tuple(int(s) for s in seeds) if all(isinstance(s, int) for s in seeds) else None


def read_eval_info(path: str | Path) -> EvalResults:
    """Parse `path`, checking that its success rate, episode count and per-episode results agree."""
    path = Path(path)
    try:
        info = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise HubError(f"cannot read the evaluation file {path}: {exc}") from exc
    overall = info.get("overall") if isinstance(info, dict) else None
    if not isinstance(overall, dict) or not isinstance(overall.get("pc_success"), int | float):
        raise HubError(
            f"{path} is not an evaluation file: it has no overall.pc_success (expected the eval_info.json written by "
            "`lerobot-awac train` or `lerobot-eval`)."
        )
    pc_success = float(overall["pc_success"])
    successes = _successes(info)
    n_episodes = _int(overall.get("n_episodes"))
    if n_episodes is None and successes is not None:
        n_episodes = len(successes)
    if not n_episodes or math.isnan(pc_success):
        raise HubError(f"{path} reports no evaluated episodes, so there is no success rate to put in the card.")
    if successes is not None:
        if len(successes) != n_episodes:
            raise HubError(f"{path} is inconsistent: n_episodes={n_episodes} but {len(successes)} per-episode results.")
        if not math.isclose(100.0 * sum(successes) / n_episodes, pc_success, abs_tol=1e-6):
            raise HubError(
                f"{path} is inconsistent: pc_success={pc_success} but {sum(successes)}/{n_episodes} episodes succeeded."
            )
    env = info.get("env") if isinstance(info.get("env"), dict) else {}
    producer = "lerobot-awac train" if "per_episode" in info and "per_task" not in info else "lerobot-eval"
    return EvalResults(
        path=path,
        producer=producer,
        n_episodes=n_episodes,
        n_successes=sum(successes) if successes is not None else None,
        pc_success=pc_success,
        avg_sum_reward=_number(overall.get("avg_sum_reward")),
        seeds=_seeds(info),
        step=_int(info.get("step")),
        env_steps=_int(info.get("env_steps")),
        phase=info.get("phase") if isinstance(info.get("phase"), str) else None,
        env_type=env.get("type"),
        task=env.get("task"),
        robot=env.get("robots"),
    )
