"""`scripts/benchmark.py`: real (tiny) runs of every method, one JSON line each, resumable, tables from the lines."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

from benchmark import run_order, summarise  # noqa: E402
from benchmark_report import targets_table  # noqa: E402


def row(phase: str, updates: int, env_steps: int, success: float) -> dict:
    return {"phase": phase, "updates": updates, "env_steps": env_steps, "success_rate": success, "n_episodes": 20}


def test_summarise_reads_offline_final_drop_and_steps_to_threshold():
    curve = [
        row("offline", 5, 0, 0.5),
        row("offline", 10, 0, 0.8),
        row("online", 15, 5, 0.6),
        row("online", 20, 10, 0.95),
        row("online", 25, 15, 0.9),
    ]
    s = summarise(curve, threshold=0.9)
    assert s["offline_success"] == 0.8 and s["final_success"] == 0.9 and s["best_success"] == 0.95
    assert s["steps_to_threshold"] == 10
    assert s["drop_at_switch"] == pytest.approx(0.2) and s["max_drop_after_switch"] == pytest.approx(0.2)
    dip_later = summarise([row("offline", 10, 0, 0.8), row("online", 15, 5, 0.85), row("online", 20, 10, 0.5)], 0.9)
    assert dip_later["drop_at_switch"] == 0.0 and dip_later["max_drop_after_switch"] == pytest.approx(0.3)
    scratch = summarise([row("online", 5, 5, 0.0), row("online", 10, 10, 0.5)], threshold=0.9)
    assert scratch["offline_success"] is None and scratch["steps_to_threshold"] is None
    already = summarise([row("offline", 10, 0, 0.95), row("online", 15, 5, 0.85)], threshold=0.9)
    assert already["steps_to_threshold"] == 0  # the pretrained policy was already there


def test_run_order_is_seed_major_with_awac_before_scratch_before_bc():
    order = run_order(["Lift", "Door"], ["bc", "scratch", "awac"], [0, 1])
    assert order[:3] == [("Lift", "awac", 0), ("Lift", "scratch", 0), ("Lift", "bc", 0)]
    assert order[3][0] == "Door" and order[6] == ("Lift", "awac", 1) and len(order) == 12


def run_row(method: str, seed: int, curve: list[dict]) -> dict:
    return {"task": "Lift", "method": method, "seed": seed, "curve": curve, **summarise(curve, threshold=0.9)}


def test_targets_table_judges_each_target_on_the_seed_mean():
    awac = [
        run_row("awac", 0, [row("offline", 10, 0, 0.9), row("online", 15, 5, 0.8), row("online", 20, 10, 0.99)]),
        run_row("awac", 1, [row("offline", 10, 0, 1.0), row("online", 15, 5, 1.0), row("online", 20, 10, 1.0)]),
    ]
    bc = [run_row("bc", 0, [row("offline", 10, 0, 0.5)]), run_row("bc", 1, [row("offline", 10, 0, 0.9)])]
    scratch = [run_row("scratch", s, [row("online", 5, 5, 0.0), row("online", 10, 10, 0.2)]) for s in (0, 1)]
    targets = {
        "offline_success": {"Lift": 0.98},
        "final_success": {"Lift": 0.99},
        "max_drop_at_switch": 0.05,
        "min_gain_over_bc": 0.2,
        "min_speedup_over_scratch": 5,
    }
    table = targets_table(targets, {"Lift": {"awac": awac, "bc": bc, "scratch": scratch}}, threshold=0.9)
    lines = {line.split(" | ")[0].lstrip("| "): line for line in table.splitlines() if line.startswith("| ")}
    assert lines["≥ 98 % after offline pretraining"].endswith("90, 100 (mean 95) | missed |")
    assert lines["≥ 99 % after fine-tuning"].endswith("99, 100 (mean 100) | met |")
    assert lines["drop at the offline → online switch ≤ 5 points"].endswith("10, 0 (mean 5) | met |")
    assert lines["AWAC offline − BC ≥ 20 points"].endswith("40, 10 (mean 25) | met |")
    speedup = lines["90 % in ≥ 5× fewer online steps than from scratch"]
    assert "AWAC 0, 0 steps" in speedup and "not within 10" in speedup and speedup.endswith("| met |")
    awac[1] = run_row("awac", 1, [row("offline", 10, 0, 0.5), row("online", 15, 5, 0.6)])  # never reaches 90 %
    table = targets_table(targets, {"Lift": {"awac": awac, "scratch": scratch}}, threshold=0.9)
    assert "AWAC reached 90 % on 1/2 seeds | missed |" in table and "BC ≥" not in table


@pytest.mark.slow
def test_benchmark_runs_every_method_once_and_a_rerun_does_nothing(tmp_path: Path):
    preset = json.loads((ROOT / "configs/benchmark/lift.json").read_text())
    preset.update(
        offline_steps=20,
        online_steps=30,
        random_steps=10,
        batch_size=32,
        eval_episodes=1,
        offline_eval_freq=10,
        online_eval_freq=15,
        log_freq=10,
    )
    preset["dataset"]["repo_id"] = "local/tiny"
    (tmp_path / "lift.json").write_text(json.dumps(preset))
    (tmp_path / "data.yaml").write_text(
        "expert_episodes: 1\nsuboptimal_episodes: 1\nseed: 0\nsuboptimal:\n  sources: [failed_grasp]\n"
    )
    plan = {
        "output_dir": str(tmp_path / "out"),
        "data_config": str(tmp_path / "data.yaml"),
        "seeds": [0],
        "jobs": 2,
        "methods": ["awac", "scratch", "bc"],
        "tasks": {"Lift": {"preset": str(tmp_path / "lift.json"), "dataset": "tiny"}},
        "targets": {"final_success": {"Lift": 0.99}},
    }
    (tmp_path / "plan.json").write_text(json.dumps(plan))
    cmd = [
        sys.executable,
        str(ROOT / "scripts/benchmark.py"),
        f"--config={tmp_path / 'plan.json'}",
        f"--docs-dir={tmp_path / 'docs'}",
    ]
    first = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-3000:]
    rows = [json.loads(line) for line in (tmp_path / "out/results.jsonl").read_text().splitlines()]
    assert sorted(r["method"] for r in rows) == ["awac", "bc", "scratch"]
    by = {r["method"]: r for r in rows}
    assert [c["updates"] for c in by["awac"]["curve"] if c["phase"] == "offline"] == [10, 20]
    assert by["awac"]["curve"][-1]["env_steps"] == 30 and by["awac"]["offline_success"] is not None
    assert all(c["phase"] == "offline" for c in by["bc"]["curve"])
    assert "--policy.weight_mode=uniform" in by["bc"]["command"]
    assert by["scratch"]["offline_success"] is None and by["scratch"]["curve"][-1]["env_steps"] == 30
    assert "--dataset.root" not in by["scratch"]["command"]
    tables = (tmp_path / "docs/benchmark/tables.md").read_text()
    assert "### Lift" in tables and "BC (same network" in tables and "| ≥ 99 % after fine-tuning | Lift |" in tables
    assert (tmp_path / "docs/benchmark/Lift.png").exists()
    summary = json.loads((tmp_path / "docs/benchmark/summary.json").read_text())
    assert summary["Lift"]["awac"]["final_success"] == [by["awac"]["final_success"]]

    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    assert "3 runs already finished, 0 to go" in again.stdout
    assert len((tmp_path / "out/results.jsonl").read_text().splitlines()) == 3
