"""Errors caused by what the user asked for (flags, input files, the output location).

The CLIs print their message and exit with status 1 instead of a traceback, so each message names the problem and
the fix.
"""


class DataError(Exception):
    """Base of the user-facing errors of `lerobot_awac.data`."""


class ConfigError(DataError, ValueError):
    """A flag value that cannot work."""


class DatasetConflictError(DataError):
    """The output location holds something this run must not touch."""


class RobomimicFormatError(DataError, ValueError):
    """The HDF5 file is not a usable robomimic low-dim dataset for this task."""
