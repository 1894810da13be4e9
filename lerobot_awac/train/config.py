"""`lerobot-awac train` configuration: a draccus dataclass, like LeRobot's TrainPipelineConfig.

lerobot-awac train --config_path=configs/lift.json --policy.temperature=0.3 --online_steps=20000
lerobot-awac train --policy.path=outputs/x/checkpoints/last/pretrained_model ...   (start from any AWAC checkpoint)
lerobot-awac train --output_dir=outputs/x --resume=true                           (continue after a crash)
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import draccus

from lerobot_awac.envs.configuration import RobosuiteEnvConfig
from lerobot_awac.policy.configuration_awac import AWACConfig

TRAIN_CONFIG_FILE = "awac_train_config.json"


@dataclass
class DatasetConfig:
    """The offline data: a local LeRobotDataset (e.g. from `lerobot-awac collect`)."""

    repo_id: str | None = None
    root: str | None = None
    episodes: list[int] | None = None


@dataclass
class AWACTrainConfig:
    """Offline pretraining then online fine-tuning, sharing one replay buffer.

    Args:
        offline_steps: AWAC updates on the dataset before any env interaction (the paper: 25k).
        online_steps: env steps of online fine-tuning (0 = offline-only training).
        updates_per_env_step: update-to-data ratio of the online phase (the paper: 1).
        batch_size: defaults to the policy's (1024, the paper's).
        buffer_capacity: replay-buffer size (the paper: 1e5–1e6); must hold the dataset when offline data is kept.
        keep_offline_data: never overwrite the dataset's transitions (the paper's design).
        online_ratio: sample this fixed fraction of each batch from online data; None = uniform over the buffer.
        from_scratch: no dataset; online learning from random initialisation (the baseline prior data must beat).
        random_steps: from scratch only: uniformly random actions for the first env steps (also sets state stats).
        num_envs / async_envs: collection workers; async workers simulate while the learner updates.
        eval_episodes / eval_num_envs / eval_seed: deterministic-policy evaluation (seeds eval_seed, eval_seed+1, …).
        offline_eval_freq: evaluate (and checkpoint) every N offline updates, and at the end of the offline phase.
        online_eval_freq: evaluate (and checkpoint) every N online env steps, and at the end.
        log_freq: log losses and Q statistics every N updates.
        threads: torch CPU threads for the learner (None = torch's default).
    """

    dataset: DatasetConfig = field(default_factory=DatasetConfig)
    env: RobosuiteEnvConfig = field(default_factory=RobosuiteEnvConfig)
    policy: AWACConfig = field(default_factory=AWACConfig)
    output_dir: str | None = None
    resume: bool = False
    seed: int = 0

    offline_steps: int = 25_000
    online_steps: int = 50_000
    updates_per_env_step: float = 1.0
    batch_size: int | None = None
    buffer_capacity: int = 1_000_000
    keep_offline_data: bool = True
    online_ratio: float | None = None
    from_scratch: bool = False
    random_steps: int = 2_000

    num_envs: int = 1
    async_envs: bool = True
    eval_episodes: int = 20
    eval_num_envs: int = 1
    eval_seed: int = 1_000_000
    offline_eval_freq: int = 5_000
    online_eval_freq: int = 10_000
    log_freq: int = 1_000
    threads: int | None = None

    def validate(self) -> None:
        """Checked after parsing (draccus would bury a __post_init__ error inside a decoding error)."""
        if self.online_ratio is not None and not 0.0 < self.online_ratio < 1.0:
            raise ValueError(f"online_ratio must be in (0, 1) or None, got {self.online_ratio}")
        if self.online_ratio is not None and not self.keep_offline_data:
            raise ValueError("online_ratio needs keep_offline_data=true (offline and online data must stay apart)")
        if self.from_scratch and self.dataset.repo_id:
            raise ValueError("--from_scratch=true trains without prior data: drop --dataset.repo_id.")
        if not self.from_scratch and not self.dataset.repo_id:
            raise ValueError(
                "no offline data: pass --dataset.repo_id=… --dataset.root=… (record one with `lerobot-awac collect`), "
                "or --from_scratch=true for the online-from-scratch baseline."
            )
        if self.from_scratch and self.offline_steps:
            self.offline_steps = 0  # nothing to pretrain on
        for name in ("offline_steps", "online_steps", "eval_episodes", "num_envs", "eval_num_envs"):
            if getattr(self, name) < 0 or (name.endswith("num_envs") and getattr(self, name) < 1):
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.updates_per_env_step < 0:
            raise ValueError(f"updates_per_env_step must be >= 0, got {self.updates_per_env_step}")

    @property
    def effective_batch_size(self) -> int:
        return self.batch_size or self.policy.batch_size


def _pop_arg(args: list[str], name: str) -> str | None:
    """Remove `--name=value` from args and return value (the last one wins, as in draccus)."""
    value = None
    for arg in list(args):
        if arg.startswith(f"--{name}="):
            value = arg.split("=", 1)[1]
            args.remove(arg)
    return value


def parse_train_config(argv: list[str] | None = None, defaults: dict[str, str] | None = None) -> AWACTrainConfig:
    """draccus parsing with LeRobot's conventions: `--config_path=…json`, `--policy.path=…`, `--resume=true`.

    Precedence: command-line flags > `--config_path` file (or, when resuming, the run's saved config) > `defaults`.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    policy_path = _pop_arg(args, "policy.path")
    config_path = _pop_arg(args, "config_path")
    resume = any(a in ("--resume=true", "--resume=True", "--resume") for a in args)
    output_dir = next((a.split("=", 1)[1] for a in args if a.startswith("--output_dir=")), None)
    if resume and config_path is None:
        if output_dir is None:
            raise ValueError("--resume=true needs --output_dir=<the run to continue>.")
        saved = Path(output_dir) / TRAIN_CONFIG_FILE
        if not saved.exists():
            raise FileNotFoundError(f"cannot resume: {saved} does not exist (is {output_dir} a lerobot-awac run?).")
        config_path = str(saved)
    if config_path is not None and not Path(config_path).exists():
        raise FileNotFoundError(f"--config_path={config_path} does not exist.")
    default_args = [f"--{k}={v}" for k, v in (defaults or {}).items() if not any(a.startswith(f"--{k}=") for a in args)]
    if config_path is not None:  # the file's values beat the subcommand's defaults
        default_args = []
    cfg = draccus.parse(AWACTrainConfig, config_path=config_path, args=default_args + args)
    if policy_path is not None:
        overrides = [f"--{a[len('--policy.') :]}" for a in args if a.startswith("--policy.")]
        cfg.policy = AWACConfig.from_pretrained(policy_path, cli_overrides=overrides)
        cfg.policy.pretrained_path = Path(policy_path)
    cfg.validate()
    return cfg
