"""The model card (README.md) of an exported AWAC policy: only facts read from the checkpoint's files.

Rows whose value no file recorded are dropped, and a section with no rows is dropped with its heading; in particular
there is no Evaluation section without an evaluation file.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from huggingface_hub import ModelCardData

from lerobot_awac.hub.facts import CardFacts
from lerobot_awac.hub.folder import CURVE

PAPER = "https://arxiv.org/abs/2006.09359"

# (train_config.json key, label): what a run of stock lerobot-train or lerobot-awac train records about itself.
TRAINING_ROWS = (
    ("steps", "training steps"),
    ("offline_steps", "offline updates"),
    ("online_steps", "online env steps"),
    ("updates_per_env_step", "updates per env step"),
    ("from_scratch", "from scratch (no prior data)"),
    ("keep_offline_data", "offline data kept in the replay buffer"),
    ("online_ratio", "online fraction of each batch"),
    ("seed", "seed"),
)
# (config.json key, label): the AWAC hyperparameters of the exported policy.
HYPERPARAMETER_ROWS = (
    ("temperature", "temperature λ (w = exp(A/λ))"),
    ("weight_mode", "weight mode"),
    ("max_weight", "max weight"),
    ("discount", "discount γ"),
    ("tau", "target update τ"),
    ("num_q_networks", "Q networks"),
    ("num_value_samples", "action samples for V(s)"),
    ("reward_scale", "reward scale"),
    ("actor_lr", "actor learning rate"),
    ("critic_lr", "critic learning rate"),
    ("actor_weight_decay", "actor weight decay"),
    ("grad_clip_norm", "gradient clip norm"),
    ("actor_hidden_dims", "actor hidden sizes"),
    ("critic_hidden_dims", "critic hidden sizes"),
    ("state_dependent_std", "state-dependent std"),
    ("log_std_min", "log std min"),
    ("log_std_max", "log std max"),
    ("min_state_std", "state std floor (normaliser)"),
)


def format_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def format_seeds(seeds: Sequence[int]) -> str:
    """`1000–1049` for consecutive seeds, else the list."""
    if len(seeds) > 2 and list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def _table(rows: Iterable[tuple[str, Any]]) -> list[str]:
    rows = [(k, v) for k, v in rows if v is not None and v != ""]
    if not rows:
        return []
    return ["| | |", "|---|---|", *(f"| {k} | {v} |" for k, v in rows), ""]


def _section(title: str, lines: list[str]) -> list[str]:
    return [f"## {title}", "", *lines] if lines else []


def _features(features: dict[str, Any]) -> str:
    return ", ".join(f"`{key}` {tuple(ft.get('shape', ()))}" for key, ft in features.items())


def _title(facts: CardFacts) -> str:
    if facts.task and facts.env_type == "robosuite":
        return f"AWAC policy for robosuite {facts.task}" + (f" ({facts.robot})" if facts.robot else "")
    return f"AWAC policy for {facts.task}" if facts.task else "AWAC policy"


def _model(facts: CardFacts) -> list[str]:
    cfg = facts.config
    weights = (
        "**actor only** (`export_actor_only: true` in config.json): the critic head was left out for deployment, "
        "so this policy acts but cannot be fine-tuned"
        if cfg.get("export_actor_only")
        else "actor and critic head (Q networks and their target copies)"
    )
    return _table(
        [
            ("policy type", f"`awac`: [AWAC]({PAPER}) (Advantage-Weighted Actor-Critic), Gaussian actor, Q ensemble"),
            ("weights", weights),
            ("inputs", _features(cfg.get("input_features", {}))),
            ("outputs", _features(cfg.get("output_features", {}))),
            ("checkpoint step", facts.step),
            ("AWAC updates (`num_updates`)", facts.num_updates),
        ]
    )


def _task(facts: CardFacts) -> list[str]:
    descriptions = ", ".join(f'"{t}"' for t in facts.dataset.tasks) if facts.dataset else None
    return _table(
        [
            ("environment", facts.env_type),
            ("task", facts.task),
            ("robot", facts.robot),
            ("episode horizon (env steps)", facts.horizon),
            ("task description (dataset)", descriptions),
        ]
    )


def _data(facts: CardFacts) -> list[str]:
    ds = facts.dataset
    if ds is None:
        return []
    episodes = ds.episodes
    if episodes is not None and ds.total_episodes is not None and episodes != ds.total_episodes:
        episodes = f"{episodes} of {ds.total_episodes}"
    sources = ", ".join(
        f"{name}: {c.episodes}" + (f" ({c.successes} successful)" if c.successes is not None else "")
        for name, c in ds.sources.items()
    )
    return _table(
        [
            ("dataset", f"`{ds.repo_id}`" if ds.repo_id else None),
            ("episodes", episodes),
            ("frames", ds.frames),
            ("fps", ds.fps),
            ("episode sources", sources),
        ]
    )


def _training(facts: CardFacts) -> list[str]:
    tc = facts.train_config or {}
    batch_size = tc.get("batch_size")
    if batch_size is None and tc:  # lerobot-awac train: None means the policy's own batch_size
        batch_size = (tc.get("policy") or {}).get("batch_size")
    rows = [(label, format_value(tc[key])) for key, label in TRAINING_ROWS if tc.get(key) is not None]
    rows.append(("batch size", batch_size))
    rows += [(label, format_value(facts.config[key])) for key, label in HYPERPARAMETER_ROWS if key in facts.config]
    return _table(rows)


def _evaluation(facts: CardFacts) -> list[str]:
    ev = facts.eval
    if ev is None:
        return []
    count = f" ({ev.n_successes} / {ev.n_episodes} episodes)" if ev.n_successes is not None else ""
    env = " ".join(x for x in (ev.env_type, ev.task, f"({ev.robot})" if ev.robot else None) if x) or None
    lines = [f"Measured by {ev.producer}; the numbers are copied from its `{ev.path.name}`.", ""]
    return lines + _table(
        [
            ("success rate", f"{ev.pc_success:.1f}%{count}"),
            ("episodes", ev.n_episodes),
            ("seeds", format_seeds(ev.seeds) if ev.seeds else None),
            ("average return (sum of rewards)", f"{ev.avg_sum_reward:.3f}" if ev.avg_sum_reward is not None else None),
            ("environment", env),
            ("training step evaluated", ev.step),
            ("training phase", ev.phase),
            ("env steps at evaluation", ev.env_steps),
        ]
    )


def _usage(facts: CardFacts) -> list[str]:
    where = facts.repo_id or "path/to/this/folder"
    lines = [
        "With the `lerobot_policy_awac` package installed:",
        "",
        "```python",
        "from lerobot.policies.factory import make_pre_post_processors",
        "",
        "import lerobot_policy_awac  # registers the `awac` policy type and its processor steps with LeRobot",
        "from lerobot_awac.policy.modeling_awac import AWACPolicy",
        "",
        f'policy = AWACPolicy.from_pretrained("{where}")',
        f'preprocessor, postprocessor = make_pre_post_processors(policy.config, pretrained_path="{where}")',
        "action = postprocessor(policy.select_action(preprocessor(observation)))",
        "```",
    ]
    if facts.env_type == "robosuite" and facts.task:
        robots = f" --env.robots={facts.robot}" if facts.robot else ""
        lines += [
            "",
            "```bash",
            f"lerobot-eval --policy.path={where} --env.type=robosuite --env.task={facts.task}{robots} "
            "--eval.n_episodes=50",
            "```",
        ]
    return lines + [""]


def card_metadata(facts: CardFacts, license: str) -> ModelCardData:
    tags = ["robotics", "lerobot", "awac", "reinforcement-learning"]
    if facts.env_type == "robosuite":
        tags.append("robosuite")
    tags += [t for t in facts.config.get("tags") or [] if t not in tags]
    return ModelCardData(
        license=facts.config.get("license") or license,
        library_name="lerobot",
        pipeline_tag="robotics",
        tags=tags,
        datasets=[facts.dataset.repo_id] if facts.dataset is not None and facts.dataset.repo_id else None,
        model_name="awac",
    )


def render_card(facts: CardFacts, license: str = "apache-2.0") -> str:
    """README.md text: YAML metadata for the Hub, then the sections that have facts."""
    lines = ["---", card_metadata(facts, license).to_yaml(), "---", "", f"# {_title(facts)}", ""]
    lines += _section("Model", _model(facts))
    lines += _section("Task", _task(facts))
    lines += _section("Training data", _data(facts))
    lines += _section("Training", _training(facts))
    lines += _section("Evaluation", _evaluation(facts))
    if facts.has_curve:
        lines += _section("Learning curve", [f"![Learning curve]({CURVE})", ""])
    lines += _section("Use", _usage(facts))
    return "\n".join(lines).rstrip() + "\n"
