"""Errors of `lerobot-awac export` / `push`: one line naming the problem and the fix, no traceback."""

from __future__ import annotations


class HubError(Exception):
    """A problem with the user's input (paths, eval file, token) rather than a bug."""
