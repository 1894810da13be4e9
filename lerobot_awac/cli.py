"""`lerobot-awac <subcommand> [--flags]`: thin dispatch to each subcommand's draccus `main()`."""

from __future__ import annotations

import importlib
import sys

# subcommand -> "module:function"; each target parses its own draccus flags from sys.argv.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "collect": ("lerobot_awac.data.collect", "Record scripted-expert and suboptimal demos as a LeRobotDataset"),
    "import-robomimic": ("lerobot_awac.data.robomimic", "Convert a robomimic low-dim HDF5 into a LeRobotDataset"),
    "train": ("lerobot_awac.train.train", "Offline pretraining then online fine-tuning (fast in-memory trainer)"),
    "finetune": ("lerobot_awac.train.train", "Online fine-tuning of a pretrained policy (offline phase off)"),
    "export": ("lerobot_awac.hub.export", "Write a checkpoint in the Hub layout with a model card"),
    "push": ("lerobot_awac.hub.push", "Upload an exported policy to the Hugging Face Hub"),
}


def _usage() -> str:
    lines = ["usage: lerobot-awac <subcommand> [--flag=value ...]", "", "subcommands:"]
    lines += [f"  {name:<18}{help_}" for name, (_, help_) in SUBCOMMANDS.items()]
    lines.append("\n`lerobot-awac <subcommand> --help` lists the flags of one subcommand.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return
    name, rest = argv[0], argv[1:]
    if name not in SUBCOMMANDS:
        sys.exit(f"lerobot-awac: unknown subcommand {name!r}.\n\n{_usage()}")
    module = importlib.import_module(SUBCOMMANDS[name][0])
    # draccus/LeRobot parsers read sys.argv, so hand them exactly this subcommand's flags.
    sys.argv = [f"lerobot-awac {name}", *rest]
    entry = getattr(module, "finetune_main" if name == "finetune" else "main")
    entry()


if __name__ == "__main__":
    main()
