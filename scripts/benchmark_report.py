"""Tables and curves from `scripts/benchmark.py`'s results.jsonl: docs/benchmark/{summary.json,tables.md,*.png}.

    .venv/bin/python scripts/benchmark.py --report

Every number comes from the runs' curve.jsonl rows (deterministic policy, fixed evaluation seeds); mean ± std are over
the seeds that have finished, and the table says how many that is. The tables are also written into docs/RESULTS.md
between the `<!-- benchmark:begin -->` / `<!-- benchmark:end -->` markers.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
from benchmark import summarise

from lerobot_awac.train.curve import save_figure

BEGIN, END = "<!-- benchmark:begin -->", "<!-- benchmark:end -->"
METHOD_LABEL = {"awac": "AWAC offline → online", "bc": "BC (same network, weights = 1)", "scratch": "AWAC from scratch"}


def read_rows(out: Path, threshold: float) -> list[dict[str, Any]]:
    path = out / "results.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.exists() else []
    latest: dict[tuple, dict] = {}
    for row in rows:  # a run recorded twice (never by benchmark.py itself) counts once: the latest line
        latest[(row["task"], row["method"], row["seed"])] = row
    # the figures are recomputed from each run's curve, so lines written by an older benchmark.py get every column
    return [{**row, **summarise(row["curve"], threshold)} for row in latest.values()]


def mean_std(values: list[float | None], scale: float = 100.0) -> str:
    vals = [v for v in values if v is not None]
    if not vals:
        return "—"
    arr = scale * np.asarray(vals, dtype=float)
    return f"{arr.mean():.0f} ± {arr.std():.0f}" if len(arr) > 1 else f"{arr[0]:.0f}"


def curve_points(rows: list[dict[str, Any]], phase: str, x: str) -> tuple[np.ndarray, np.ndarray]:
    """x values every seed evaluated at, and the seeds' success rates there (seeds × points), in %."""
    per_seed = []
    for row in rows:
        points = [r for r in row["curve"] if r["phase"] == phase]
        if phase == "online":  # the online curve starts where pretraining ended
            points = [r for r in row["curve"] if r["phase"] == "offline"][-1:] + points
        per_seed.append({r[x]: 100 * r["success_rate"] for r in points})
    if not per_seed:
        return np.zeros(0), np.zeros((0, 0))
    common = sorted(set.intersection(*(set(p) for p in per_seed)))
    return np.asarray(common), np.asarray([[p[c] for c in common] for p in per_seed])


def steps_label(rows: list[dict[str, Any]]) -> str:
    steps = [r["steps_to_threshold"] for r in rows]
    if not rows:
        return "no run finished yet"
    reached = [s for s in steps if s is not None]
    if len(reached) < len(rows):
        median = f" (median {np.median(reached):.0f})" if reached else ""
        return f"{len(reached)}/{len(rows)} seeds reached it{median}"
    return f"{np.mean(reached):.0f} ± {np.std(reached):.0f}"


def gain_over_bc(awac: list[dict[str, Any]], bc: list[dict[str, Any]]) -> list[float]:
    """AWAC's offline success minus BC's, for every seed both have finished."""
    return [a["offline_success"] - b["offline_success"] for a in awac for b in bc if a["seed"] == b["seed"]]


def task_table(task: str, by_method: dict[str, list[dict[str, Any]]], threshold: float) -> str:
    awac, bc, scratch = by_method.get("awac", []), by_method.get("bc", []), by_method.get("scratch", [])
    online_budget = max((r["curve"][-1]["env_steps"] for r in awac + scratch), default=0)
    lines = [
        f"### {task}",
        "",
        "| method | seeds | episodes / eval | success after offline | success after online | best eval |",
        "|---|---|---|---|---|---|",
    ]
    for method, rows in (("bc", bc), ("awac", awac), ("scratch", scratch)):
        if not rows:
            continue
        offline = mean_std([r["offline_success"] for r in rows]) if method != "scratch" else "—"
        online = mean_std([r["final_success"] for r in rows]) if method != "bc" else "—"
        lines.append(
            f"| {METHOD_LABEL[method]} | {len(rows)} | {rows[0]['n_episodes']} | {offline} | {online} | "
            f"{mean_std([r['best_success'] for r in rows])} |"
        )
    lines += ["", f"Online budget: {online_budget} env steps. Success in %, mean ± std over seeds."]
    if awac:
        at_switch = [r["drop_at_switch"] for r in awac if r["drop_at_switch"] is not None]
        worst = [r["max_drop_after_switch"] for r in awac if r["max_drop_after_switch"] is not None]
        if at_switch:
            lines.append(
                f"Drop at the offline → online switch (first online evaluation vs the pretrained policy): "
                f"{mean_std(at_switch)} points; largest drop below the pretrained policy at any online evaluation: "
                f"{mean_std(worst)} points (worst seed {100 * max(worst):.0f})."
            )
    if awac or scratch:
        lines.append(
            f"Online env steps until the first evaluation at ≥ {100 * threshold:.0f} % (0 = already after "
            f"pretraining): AWAC offline → online {steps_label(awac)}; from scratch {steps_label(scratch)}."
        )
    gap = gain_over_bc(awac, bc)
    if gap:
        lines.append(f"AWAC offline − BC, same seeds: {mean_std(gap)} points.")
    return "\n".join(lines) + "\n"


def mean_or_none(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def per_seed(values: list[float | None], scale: float = 100.0) -> str:
    """`90, 95, — (mean 92)`: every seed in seed order, then the mean of those that have a value."""
    shown = ", ".join("—" if v is None else f"{scale * v:.0f}" for v in values)
    return f"{shown} (mean {scale * mean_or_none(values):.0f})" if sum(v is not None for v in values) > 1 else shown


def speedup_cell(awac: list[dict[str, Any]], scratch: list[dict[str, Any]], threshold: float, goal: float):
    """(measured, met): online steps to the threshold, AWAC against from scratch. A from-scratch seed that never got
    there counts as its whole budget, so the ratio is then a lower bound; AWAC already there after pretraining (0
    steps) makes it unbounded."""
    steps = [r["steps_to_threshold"] for r in awac]
    if not awac or not scratch:
        return "—", None
    reached = [s for s in steps if s is not None]
    if len(reached) < len(steps):
        return f"AWAC reached {100 * threshold:.0f} % on {len(reached)}/{len(steps)} seeds", False
    budget = max(r["curve"][-1]["env_steps"] for r in scratch)
    scratch_steps = [r["steps_to_threshold"] for r in scratch]
    bound = any(s is None for s in scratch_steps)
    scratch_mean = float(np.mean([budget if s is None else s for s in scratch_steps]))
    awac_mean = float(np.mean(reached))
    ratio = "unbounded" if awac_mean == 0 else f"{'≥ ' if bound else ''}{scratch_mean / awac_mean:.1f}×"
    scratch_text = (
        f"not within {budget}"
        if all(s is None for s in scratch_steps)
        else ", ".join(f"> {budget}" if s is None else str(s) for s in scratch_steps)
    )
    already = " (already there after pretraining)" if awac_mean == 0 else ""
    text = f"AWAC {', '.join(map(str, reached))} steps{already}; from scratch {scratch_text} (ratio {ratio})"
    return text, awac_mean == 0 or scratch_mean / awac_mean >= goal


def targets_table(targets: dict[str, Any], grouped: dict[str, dict[str, list[dict[str, Any]]]], threshold: float):
    """The issue's targets against what finished, one row per target and task; judged on the mean over seeds."""
    lines = [
        "### Against the targets",
        "",
        "Judged on the mean over the seeds that finished; values in %, seed by seed. Why each miss happens and "
        "what would close it is discussed below the tables.",
        "",
        "| target | task | measured | |",
        "|---|---|---|---|",
    ]

    def add(target: str, task: str, measured: str, met: bool | None) -> None:
        lines.append(f"| {target} | {task} | {measured} | {'—' if met is None else 'met' if met else 'missed'} |")

    for key, label in (("offline_success", "after offline pretraining"), ("final_success", "after fine-tuning")):
        for task, goal in targets.get(key, {}).items():
            values = [r[key] for r in grouped.get(task, {}).get("awac", [])]
            mean = mean_or_none(values)
            add(
                f"≥ {100 * goal:.0f} % {label}",
                task,
                per_seed(values) if values else "—",
                None if mean is None else mean >= goal,
            )
    tasks = {task: (m.get("awac", []), m.get("bc", []), m.get("scratch", [])) for task, m in grouped.items()}
    if "max_drop_at_switch" in targets:
        goal = targets["max_drop_at_switch"]
        label = f"drop at the offline → online switch ≤ {100 * goal:.0f} points"
        for task, (awac, _, _) in tasks.items():
            drops = [r["drop_at_switch"] for r in awac]
            mean = mean_or_none(drops)
            if not awac:
                continue
            if not any(r["offline_success"] for r in awac):
                add(label, task, "nothing to drop: 0 % after pretraining", None)
            else:
                add(label, task, per_seed(drops), None if mean is None else mean <= goal + 1e-9)
    if "min_gain_over_bc" in targets:
        goal = targets["min_gain_over_bc"]
        for task, (awac, bc, _) in tasks.items():
            gaps = gain_over_bc(awac, bc)
            if gaps:
                add(
                    f"AWAC offline − BC ≥ {100 * goal:.0f} points",
                    task,
                    per_seed(gaps),
                    float(np.mean(gaps)) >= goal - 1e-9,
                )
    if "min_speedup_over_scratch" in targets:
        goal = targets["min_speedup_over_scratch"]
        for task, (awac, _, scratch) in tasks.items():
            measured, met = speedup_cell(awac, scratch, threshold, goal)
            add(f"{100 * threshold:.0f} % in ≥ {goal:g}× fewer online steps than from scratch", task, measured, met)
    return "\n".join(lines) + "\n"


def plot_task(task: str, by_method: dict[str, list[dict[str, Any]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_off, ax_on) = plt.subplots(1, 2, figsize=(11, 4))

    def band(ax, x, y, label, color):
        if len(x) == 0:
            return
        mean, std = y.mean(0), y.std(0)
        ax.plot(x, mean, marker="o", label=f"{label} (n={len(y)})", color=color)
        ax.fill_between(x, mean - std, mean + std, alpha=0.2, color=color)

    band(ax_off, *curve_points(by_method.get("awac", []), "offline", "updates"), "AWAC", "C0")
    band(ax_off, *curve_points(by_method.get("bc", []), "offline", "updates"), "BC", "C2")
    ax_off.set(xlabel="offline gradient updates", ylabel="success rate (%)", title="offline, mixed data")
    band(ax_on, *curve_points(by_method.get("awac", []), "online", "env_steps"), "AWAC offline → online", "C0")
    band(ax_on, *curve_points(by_method.get("scratch", []), "online", "env_steps"), "AWAC from scratch", "C3")
    ax_on.set(xlabel="online env steps", ylabel="success rate (%)", title="online")
    for ax in (ax_off, ax_on):
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(loc="best", framealpha=0.6)
    fig.suptitle(f"{task}: mean ± std over seeds")
    save_figure(fig, path)


def write_report(cfg: dict[str, Any], out: Path, docs: Path) -> str:
    threshold = cfg.get("success_threshold", 0.9)
    rows = read_rows(out, threshold)
    grouped: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for row in sorted(rows, key=lambda r: r["seed"]):
        grouped[row["task"]][row["method"]].append(row)
    target = docs / "benchmark"
    target.mkdir(parents=True, exist_ok=True)
    sections, summary = [], {}
    for task in cfg["tasks"]:
        if task not in grouped:
            continue
        sections.append(task_table(task, grouped[task], threshold))
        sections[-1] += f"\n![{task}](benchmark/{task}.png)\n"  # relative to docs/RESULTS.md
        plot_task(task, grouped[task], target / f"{task}.png")
        summary[task] = {
            method: {
                "seeds": [r["seed"] for r in runs],
                **{
                    key: [r[key] for r in runs]
                    for key in ("offline_success", "final_success", "best_success", "steps_to_threshold")
                },
                "command": runs[0]["command"],
            }
            for method, runs in grouped[task].items()
        }
    if sections and cfg.get("targets"):
        sections.append(targets_table(cfg["targets"], grouped, threshold))
    text = "\n".join(sections) if sections else "No benchmark run has finished yet.\n"
    (target / "tables.md").write_text(text.replace("](benchmark/", "]("))  # this file sits next to the PNGs
    (target / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    results = docs / "RESULTS.md"
    if results.exists():
        page = results.read_text()
        if BEGIN in page and END in page:
            head, rest = page.split(BEGIN, 1)
            results.write_text(f"{head}{BEGIN}\n{text}{END}{rest.split(END, 1)[1]}")
    print(text)
    return text
