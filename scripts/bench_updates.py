"""Gradient updates per second of the AWAC update on this machine (CPU), printed as JSON.

.venv/bin/python scripts/bench_updates.py --threads 2 --batch-size 1024 --dtype float32 bfloat16
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import torch
from lerobot.configs.types import FeatureType, PolicyFeature

from lerobot_awac.policy.configuration_awac import AWACConfig
from lerobot_awac.policy.modeling_awac import AWACPolicy


def make_policy(state_dim: int, env_dim: int, action_dim: int, dtype: str) -> AWACPolicy:
    cfg = AWACConfig(
        device="cpu",
        dtype=dtype,
        input_features={
            "observation.state": PolicyFeature(FeatureType.STATE, (state_dim,)),
            "observation.environment_state": PolicyFeature(FeatureType.ENV, (env_dim,)),
        },
        output_features={"action": PolicyFeature(FeatureType.ACTION, (action_dim,))},
    )
    return AWACPolicy(cfg)


def bench(batch_size: int, dtype: str, seconds: float, warmup: int = 5) -> dict:
    policy = make_policy(9, 10, 7, dtype)
    optimizer = torch.optim.Adam(policy.get_optim_params())
    dim = policy.config.state_dim
    batch = {
        "state": torch.randn(batch_size, dim),
        "action": torch.rand(batch_size, 7) * 2 - 1,
        "reward": (torch.rand(batch_size) < 0.1).float(),
        "next_state": torch.randn(batch_size, dim),
        "terminal": (torch.rand(batch_size) < 0.05).float(),
    }
    autocast = torch.autocast("cpu", dtype=torch.bfloat16, enabled=dtype == "bfloat16")

    def step() -> None:
        with autocast:
            loss, _ = policy.compute_loss(**batch)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        policy.update()

    for _ in range(warmup):
        step()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        step()
        n += 1
    elapsed = time.perf_counter() - start
    return {
        "batch_size": batch_size,
        "dtype": dtype,
        "updates": n,
        "seconds": round(elapsed, 2),
        "updates_per_s": round(n / elapsed, 1),
        "ms_per_update": round(1000 * elapsed / n, 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--batch-size", type=int, nargs="+", default=[1024])
    parser.add_argument("--dtype", nargs="+", default=["float32", "bfloat16"])
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    results = [bench(b, d, args.seconds) for b in args.batch_size for d in args.dtype]
    print(
        json.dumps(
            {
                "machine": platform.processor() or platform.machine(),
                "threads": args.threads,
                "torch": torch.__version__,
                "networks": "actor 2x256, twin Q 2x256",
                "results": results,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
