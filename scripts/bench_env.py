#!/usr/bin/env python
"""Env throughput: robosuite env steps per second per task, one process vs N async workers, printed as JSON.

    .venv/bin/python scripts/bench_env.py                       # all tasks, Panda, 2 workers
    .venv/bin/python scripts/bench_env.py --tasks Lift Door --steps 300 --output bench_env.json

Random actions; episodes restart at their end (reset time counts, ~1 ms). Async workers are started and warmed up
before timing, so the figure is steady-state throughput, not start-up. The machine's load average is recorded because
other processes share the cores.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_awac.envs.features import TASKS
from lerobot_awac.envs.robosuite_env import RobosuiteEnv
from lerobot_awac.envs.vector import make_vector_env


def single_process_steps_per_s(env_kwargs: dict[str, Any], steps: int, seed: int) -> float:
    env = RobosuiteEnv(**env_kwargs)
    rng = np.random.default_rng(seed)
    try:
        env.reset(seed=seed)
        env.step(np.zeros(7))  # first step pays one-off costs
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 7))
            if terminated or truncated:
                env.reset()
        return steps / (time.perf_counter() - start)
    finally:
        env.close()


def async_steps_per_s(env_kwargs: dict[str, Any], steps: int, workers: int, seed: int) -> float:
    vec = make_vector_env(workers, use_async=True, **env_kwargs)
    rng = np.random.default_rng(seed)
    try:
        vec.reset(seed=[seed + i for i in range(workers)])
        for _ in range(5):  # warm-up: every worker has built its scene
            vec.step(np.zeros((workers, 7)))
        start = time.perf_counter()
        for _ in range(steps):
            vec.step(rng.uniform(-1, 1, (workers, 7)))  # finished episodes autoreset in the workers
        return steps * workers / (time.perf_counter() - start)
    finally:
        vec.close()


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), choices=list(TASKS))
    parser.add_argument("--robot", default="Panda")
    parser.add_argument("--steps", type=int, default=200, help="timed env steps per env (per worker when async)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--camera-names", default="", help="e.g. agentview (needs MUJOCO_GL=egl or osmesa)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", type=Path, help="also write the JSON here")
    args = parser.parse_args(argv)

    results: dict[str, Any] = {}
    for task in args.tasks:
        env_kwargs = {"task": task, "robots": args.robot, "camera_names": args.camera_names}
        single = single_process_steps_per_s(env_kwargs, args.steps, args.seed)
        parallel = async_steps_per_s(env_kwargs, args.steps, args.workers, args.seed)
        results[task] = {
            "one_process_steps_per_s": round(single, 1),
            f"async_{args.workers}_workers_steps_per_s": round(parallel, 1),
            "speedup": round(parallel / single, 2),
        }
    report = {
        "robot": args.robot,
        "camera_names": args.camera_names or None,
        "timed_steps_per_env": args.steps,
        "workers": args.workers,
        "machine": {"cpu_count": os.cpu_count(), "load_avg_1min_at_end": round(os.getloadavg()[0], 2)},
        "platform": platform.platform(),
        "results": results,
    }
    text = json.dumps(report, indent=2)
    print(text)
    if args.output is not None:
        args.output.write_text(text + "\n")
    return report


if __name__ == "__main__":
    main()
