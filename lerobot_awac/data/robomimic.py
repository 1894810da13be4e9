"""`lerobot-awac import-robomimic`: convert a robomimic low-dim HDF5 into our LeRobotDataset layout.

    lerobot-awac import-robomimic --hdf5=low_dim.hdf5 --env.task=Lift --dataset.repo_id=local/lift_mh --dataset.root=DIR

robomimic's layout: `data` (attribute `env_args`, a JSON string with `env_name` and `env_kwargs`), `data/demo_<i>/`
with `actions` (N, 7), `rewards` (N,), `dones` (N,) and `obs/<key>` (N, ...); optional `mask/<filter>` lists of demo
names. Our `observation.state` is robomimic's `robot0_eef_pos` + `robot0_eef_quat` + `robot0_gripper_qpos` and
`observation.environment_state` its `object`, so nothing is re-simulated: frames, actions and rewards are copied.

The whole file is checked before anything is written, and the dataset is built in `<root>.partial` and renamed into
place at the end, so bad input never leaves or overwrites anything.

No `from __future__ import annotations` here: LeRobot's `parser.wrap` reads the config class from the annotation.
"""

import json
import logging
import re
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from lerobot.configs import parser
from tqdm import tqdm

from lerobot_awac.cli_errors import run_cli
from lerobot_awac.data.errors import ConfigError, DataError, RobomimicFormatError
from lerobot_awac.data.rollout import EpisodeRecord, EpisodeSpec
from lerobot_awac.data.staging import default_root, plan_output, publish
from lerobot_awac.data.writer import DemoWriter, read_episode_sources
from lerobot_awac.envs.features import FPS, STATE_FIELDS, dataset_features, env_state_dim, state_dim, task_spec

logger = logging.getLogger(__name__)

OBJECT_KEY = "object"  # robomimic's name for robosuite's `object-state`
OBS_KEYS = (*STATE_FIELDS, OBJECT_KEY)


@dataclass
class ImportEnvConfig:
    task: str = "Lift"  # must match the file's env_args["env_name"]
    robots: str = "Panda"


@dataclass
class ImportDatasetConfig:
    repo_id: str | None = None  # required, e.g. local/lift_mh
    root: str | None = None  # default: $HF_LEROBOT_HOME/<repo_id>


@dataclass
class ImportConfig:
    hdf5: str | None = None  # the robomimic low-dim HDF5 file (required)
    env: ImportEnvConfig = field(default_factory=ImportEnvConfig)
    dataset: ImportDatasetConfig = field(default_factory=ImportDatasetConfig)
    filter_key: str | None = None  # import only the demos listed in mask/<filter_key> (e.g. "train")


@dataclass(frozen=True)
class DemoInfo:
    name: str
    length: int


def _demo_order(name: str) -> tuple[int, str]:
    match = re.search(r"(\d+)$", name)
    return (int(match.group(1)) if match else sys.maxsize, name)


def _decode(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def read_env_args(handle: Any, path: Path) -> dict[str, Any]:
    """`data.attrs["env_args"]` as a dict, or a RobomimicFormatError saying what is wrong."""
    if "data" not in handle:
        raise RobomimicFormatError(f"{path} has no 'data' group: it is not a robomimic dataset")
    raw = handle["data"].attrs.get("env_args")
    if raw is None:
        raise RobomimicFormatError(
            f"{path}: the 'data' group has no 'env_args' attribute, so its task cannot be checked; "
            "robomimic writes it (a JSON string with env_name and env_kwargs) in every dataset"
        )
    try:
        env_args = json.loads(_decode(raw))
    except json.JSONDecodeError as exc:
        raise RobomimicFormatError(f"{path}: data.attrs['env_args'] is not valid JSON ({exc})") from exc
    if not isinstance(env_args, dict) or "env_name" not in env_args:
        raise RobomimicFormatError(f"{path}: data.attrs['env_args'] has no 'env_name'")
    return env_args


def check_env(env_args: dict[str, Any], cfg: ImportConfig, path: Path) -> None:
    """The file must come from `--env.task` with `--env.robots` and OSC_POSE delta actions."""
    expected = task_spec(cfg.env.task).robosuite_name
    if env_args["env_name"] != expected:
        raise RobomimicFormatError(
            f"{path} was recorded in robosuite task {env_args['env_name']!r}, not {expected!r}: "
            f"pass --env.task={env_args['env_name']} (if supported) or the HDF5 of {cfg.env.task}"
        )
    kwargs = env_args.get("env_kwargs", {})
    robots = kwargs.get("robots")
    robots = robots[0] if isinstance(robots, list) and len(robots) == 1 else robots
    if robots is not None and robots != cfg.env.robots:
        raise RobomimicFormatError(f"{path} was recorded with robot {robots!r}, not --env.robots={cfg.env.robots}")
    controller = kwargs.get("controller_configs") or {}
    kind = controller.get("type")
    if kind == "BASIC":  # robosuite >= 1.5 composite controller
        kind = controller.get("body_parts", {}).get("right", {}).get("type")
    if kind is not None and kind != "OSC_POSE":
        raise RobomimicFormatError(
            f"{path} was recorded with the {kind} controller: its actions are not the OSC_POSE deltas our env takes"
        )
    version = env_args.get("env_version")
    if version is not None and not str(version).startswith("1.5"):
        logger.warning(
            "%s was recorded with robosuite %s (this env runs 1.5): `object` is copied as stored, and some tasks "
            "(e.g. PickPlaceCan) ordered its fields differently in older versions",
            path,
            version,
        )


def list_demos(handle: Any, cfg: ImportConfig, path: Path) -> list[DemoInfo]:
    """The demos to import, in robomimic's order (demo_0, demo_1, ..., demo_10), each fully checked."""
    data = handle["data"]
    names = sorted((name for name in data.keys() if name.startswith("demo")), key=_demo_order)
    if cfg.filter_key is not None:
        mask = f"mask/{cfg.filter_key}"
        if mask not in handle:
            available = sorted(handle["mask"].keys()) if "mask" in handle else []
            raise RobomimicFormatError(f"{path} has no {mask} (filter keys: {available or 'none'})")
        wanted = {_decode(name) for name in handle[mask][()]}
        missing = sorted(wanted - set(names))
        if missing:
            raise RobomimicFormatError(f"{path}: {mask} lists demos that do not exist: {missing[:5]}")
        names = [name for name in names if name in wanted]
    if not names:
        raise RobomimicFormatError(f"{path} contains no demos (no data/demo_<i> groups)")
    state_size, env_size = state_dim(cfg.env.robots), env_state_dim(cfg.env.task)
    expected_width = {"robot0_eef_pos": 3, "robot0_eef_quat": 4, "robot0_gripper_qpos": state_size - 7}
    expected_width[OBJECT_KEY] = env_size
    demos = []
    for name in names:
        demo = data[name]
        where = f"{path}: data/{name}"
        for key in ("actions", "rewards", "dones", "obs"):
            if key not in demo:
                raise RobomimicFormatError(
                    f"{where} has no '{key}' (robomimic demos hold actions, rewards, dones, obs)"
                )
        length = demo["actions"].shape[0]
        if length == 0:
            raise RobomimicFormatError(f"{where} is empty (0 actions)")
        if demo["actions"].shape[1:] != (7,):
            raise RobomimicFormatError(f"{where}/actions has shape {demo['actions'].shape}, expected ({length}, 7)")
        for key in ("rewards", "dones"):
            if demo[key].shape not in ((length,), (length, 1)):
                raise RobomimicFormatError(f"{where}/{key} has shape {demo[key].shape}, expected ({length},)")
        for key in OBS_KEYS:
            if key not in demo["obs"]:
                raise RobomimicFormatError(
                    f"{where}/obs has no '{key}': a low-dim robomimic dataset stores {list(OBS_KEYS)} "
                    "(image-only files cannot be converted without re-simulation)"
                )
            shape = demo["obs"][key].shape
            if shape != (length, expected_width[key]):
                raise RobomimicFormatError(
                    f"{where}/obs/{key} has shape {shape}, expected ({length}, {expected_width[key]}) "
                    f"for {cfg.env.task} with {cfg.env.robots}"
                )
        demos.append(DemoInfo(name, length))
    return demos


def read_demo(handle: Any, index: int, demo: DemoInfo, sparse_reward: bool, path: Path) -> EpisodeRecord:
    """One demo as an EpisodeRecord (frames copied bit for bit, cast to the dataset dtypes)."""
    group = handle["data"][demo.name]
    try:
        obs = {key: np.asarray(group["obs"][key][()]) for key in OBS_KEYS}
        actions = np.asarray(group["actions"][()], dtype=np.float32)
        rewards = np.asarray(group["rewards"][()], dtype=np.float32).reshape(-1)
        dones = np.asarray(group["dones"][()]).reshape(-1).astype(bool)
    except (OSError, KeyError, ValueError) as exc:  # h5py's errors for truncated / corrupt chunks
        raise RobomimicFormatError(
            f"{path}: data/{demo.name} cannot be read (truncated or corrupt file?): {exc}"
        ) from exc
    state = np.concatenate([obs[key] for key in STATE_FIELDS], axis=1).astype(np.float32)
    # sparse robosuite rewards are 1 exactly on success steps; with shaped rewards only the final `done` says so
    success = rewards > 0 if sparse_reward else dones.copy()
    spec = EpisodeSpec(index, "robomimic", {}, env_seed=-1, source_seed=-1)
    return EpisodeRecord(
        spec=spec,
        state=state,
        env_state=obs[OBJECT_KEY].astype(np.float32),
        action=actions,
        reward=rewards,
        done=dones,
        success=success,
    )


def import_robomimic(cfg: ImportConfig) -> dict[str, Any]:
    """Convert `cfg.hdf5`; returns {"root", "episodes", "frames"}. Raises RobomimicFormatError on bad input."""
    import h5py

    if not cfg.hdf5:
        raise ConfigError("--hdf5 is required (the robomimic low-dim HDF5 file to convert)")
    if not cfg.dataset.repo_id:
        raise ConfigError("--dataset.repo_id is required (e.g. --dataset.repo_id=local/lift_mh)")
    try:
        task_spec(cfg.env.task)
        state_dim(cfg.env.robots)
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc
    path = Path(cfg.hdf5).expanduser().resolve()
    if not path.is_file():
        raise RobomimicFormatError(f"--hdf5={path} does not exist")
    try:
        handle = h5py.File(path, "r")
    except OSError as exc:
        raise RobomimicFormatError(f"{path} is not a readable HDF5 file (truncated or corrupt?): {exc}") from exc
    with handle:
        env_args = read_env_args(handle, path)
        check_env(env_args, cfg, path)
        demos = list_demos(handle, cfg, path)
        sparse = not env_args.get("env_kwargs", {}).get("reward_shaping", False)
        run_info = {
            "command": "import-robomimic",
            "repo_id": cfg.dataset.repo_id,
            "hdf5": str(path),
            "hdf5_bytes": path.stat().st_size,
            "env": {"task": cfg.env.task, "robots": cfg.env.robots},
            "filter_key": cfg.filter_key,
            "episodes": len(demos),
        }
        root = Path(cfg.dataset.root) if cfg.dataset.root else default_root(cfg.dataset.repo_id)
        plan = plan_output(root, run_info, "lerobot-awac import-robomimic")
        if plan.state == "complete":
            logger.info("%s already holds this import (%d episodes): nothing to do", plan.root, len(demos))
            episodes = read_episode_sources(plan.root)
            return {"root": plan.root, "episodes": len(episodes), "frames": sum(ep.length for ep in episodes)}
        task = task_spec(cfg.env.task).description
        created = plan.state == "new"
        if created:
            writer = DemoWriter.create(
                plan.staging,
                cfg.dataset.repo_id,
                dataset_features(cfg.env.task, cfg.env.robots),
                FPS,
                task,
                run_info,
                robot_type=cfg.env.robots,
            )
        else:
            writer = DemoWriter.resume(plan.staging, cfg.dataset.repo_id, task)
        logger.info(
            "importing %d demos (%d frames) of %s from %s into %s",
            len(demos),
            sum(d.length for d in demos),
            cfg.env.task,
            path,
            plan.staging,
        )
        try:
            for index in tqdm(range(writer.num_episodes, len(demos)), desc="import", unit="demo"):
                record = read_demo(handle, index, demos[index], sparse, path)
                meta = {
                    "episode_index": index,
                    "source": "robomimic",
                    "params": {"demo": demos[index].name, "hdf5": path.name},
                    "success": record.succeeded,
                    "length": record.length,
                    "return": float(record.reward.sum()),
                }
                writer.add(record, meta)
        except RobomimicFormatError:
            writer.abort()
            if created:  # nothing of value yet: bad input leaves nothing behind
                shutil.rmtree(plan.staging, ignore_errors=True)
            raise
        except BaseException:
            writer.abort()  # rolled back to the last checkpoint by the next run of the same command
            raise
        writer.close(keep_checkpoint=False)
    publish(plan)
    frames = sum(d.length for d in demos)
    logger.info("wrote %d episodes (%d frames) to %s", len(demos), frames, plan.root)
    return {"root": plan.root, "episodes": len(demos), "frames": frames}


@parser.wrap()
def _main(cfg: ImportConfig) -> dict[str, Any]:
    return import_robomimic(cfg)


def main() -> None:
    """Console entry point (`lerobot-awac import-robomimic`): parses draccus flags from sys.argv."""
    result = run_cli(_main, "lerobot-awac import-robomimic", (DataError,))
    print(f"imported {result['episodes']} episodes ({result['frames']} frames) into {result['root']}")


if __name__ == "__main__":
    main()
