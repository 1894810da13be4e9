"""One way for every `lerobot-awac` subcommand to report a user error: `command: message`, exit status 1."""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable

from draccus.utils import DecodingError


def run_cli[T](entry: Callable[[], T], command: str, user_errors: tuple[type[BaseException], ...]) -> T:
    """Run an entry point that parses draccus flags, with logging on; user errors print one line, no traceback."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        return entry()
    except DecodingError as exc:
        sys.exit(f"{command}: {exc} (`{command} --help` lists the flags)")
    except user_errors as exc:
        sys.exit(f"{command}: {exc}")
