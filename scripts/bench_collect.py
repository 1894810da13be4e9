#!/usr/bin/env python
"""Collection throughput of `lerobot-awac collect` with 1 and 2 workers, as JSON.

    .venv/bin/python scripts/bench_collect.py --task Lift --episodes 40 --output outputs/bench_collect.json

Each run collects the same episodes (a mix of expert and suboptimal sources, so both short and full-horizon episodes)
into a fresh temporary dataset. `frames_per_s` counts recorded frames over the wall time of the whole collection:
worker start-up, simulation, parquet writing and checkpoints included (what a user waits for). `steady_frames_per_s`
leaves out the start-up (the time until the first episode arrived), which a long collection amortises.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import tempfile
import time
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")


def bench(task: str, episodes: int, workers: int, seed: int) -> dict:
    from lerobot_awac.data.collect import CollectConfig, CollectEnvConfig, DatasetConfig, collect

    with tempfile.TemporaryDirectory() as tmp:
        cfg = CollectConfig(
            env=CollectEnvConfig(task=task),
            dataset=DatasetConfig(repo_id="local/bench", root=str(Path(tmp) / "ds")),
            expert_episodes=episodes // 4,
            suboptimal_episodes=episodes - episodes // 4,
            seed=seed,
            num_workers=workers,
        )
        start = time.perf_counter()
        result = collect(cfg)
        wall = time.perf_counter() - start
    total = result["summary"]["total"]
    steady = wall - result["startup_s"]
    return {
        "workers": workers,
        "episodes": total["episodes"],
        "frames": total["frames"],
        "wall_s": round(wall, 2),
        "startup_s": round(result["startup_s"], 2),
        "frames_per_s": round(total["frames"] / wall, 1),
        "steady_frames_per_s": round(total["frames"] / steady, 1) if steady > 0 else None,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="Lift")
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)

    load_at_start = round(os.getloadavg()[0], 2)  # other users of the cores skew the numbers: record it
    runs = [bench(args.task, args.episodes, workers, args.seed) for workers in args.workers]
    report = {
        "task": args.task,
        "cpu_count": os.cpu_count(),
        "load_avg_1min_at_start": load_at_start,
        "load_avg_1min_at_end": round(os.getloadavg()[0], 2),
        "python": platform.python_version(),
        "runs": runs,
    }
    if len(runs) > 1:
        report["speedup"] = round(runs[-1]["frames_per_s"] / runs[0]["frames_per_s"], 2)
        if runs[0]["steady_frames_per_s"] and runs[-1]["steady_frames_per_s"]:
            report["steady_speedup"] = round(runs[-1]["steady_frames_per_s"] / runs[0]["steady_frames_per_s"], 2)
    text = json.dumps(report, indent=2)
    print(text)
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(text + "\n")


if __name__ == "__main__":
    main()
