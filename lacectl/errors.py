"""lacectl's own errors: one family, so a caller (and the CLI) can tell bad input from a bug.

Every error the library raises about what it was given (a scene value, a move, a
policy vector, a file, a backend name) is a LacectlError; the CLI prints these as
`lacectl: error: ...` and lets anything else keep its traceback. Each is also a
ValueError (or RuntimeError where the input is state on disk), as before.
"""
from __future__ import annotations


class LacectlError(Exception):
    """Base of every error lacectl raises about its input."""


class ConfigError(LacectlError, ValueError):
    """A scene (or other config) value is missing, malformed or out of range."""


class MoveError(LacectlError, ValueError):
    """A move has the wrong shape, a non-finite entry or an out-of-range value."""


class PolicyError(LacectlError, ValueError):
    """A parameter vector or table has the wrong shape, a NaN, or an entry out of bounds."""


class UnknownBackendError(LacectlError, ValueError):
    """No installed backend has this name."""


class BackendMismatchError(LacectlError, ValueError):
    """Data recorded on one backend was asked to run on another."""


class FileFormatError(LacectlError, ValueError):
    """A file the library reads is missing, truncated, binary or not what it should be."""


class CheckpointError(FileFormatError):
    """A checkpoint is unreadable, or belongs to a different run."""


class DatasetError(FileFormatError):
    """A dataset file is unreadable, or is not the dataset that was asked for."""


class MissingExtraError(LacectlError, ImportError):
    """An optional part needs a package that is not installed (the message names the extra)."""


class WorkerError(LacectlError, RuntimeError):
    """A worker process or actor could not be started, or died before it was ready."""
