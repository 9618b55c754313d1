"""Errors that mean "the user gave us something wrong".

The CLI turns any :class:`SnakegpError` into one line on stderr and exit code 2,
without a traceback. Library code raises these (or ``ValueError`` subclasses of
them) for bad configs, files, expressions and damage indices; anything else is a
bug and is allowed to show its traceback.
"""

from __future__ import annotations

import errno
from pathlib import Path


class SnakegpError(Exception):
    """Base class of every user-facing error of snakegp."""


class ConfigError(SnakegpError, ValueError):
    """A config file or option is missing, malformed, or out of range."""


class GenotypeError(SnakegpError, ValueError):
    """A genotype (S-expression, XML, .sexp file) cannot be parsed or is not derivable."""


class StoreError(SnakegpError):
    """An experiment directory is missing, incompatible, or already holds an experiment."""


class OperatorError(SnakegpError):
    """A researcher's operator (named in the config) raised, or returned something its
    kind must not (a wrong count, an index out of range, a tree beyond the limits)."""


class DamageError(SnakegpError, ValueError):
    """A damaged-segment specification is malformed or out of range."""


class ExecutionError(SnakegpError):
    """The evaluation backend cannot be set up (e.g. an unreachable Dask scheduler)."""


class MediaError(SnakegpError):
    """An animation cannot be written: unknown file type, or no encoder (ffmpeg) for it."""


class OutputError(SnakegpError):
    """A file cannot be written: a full disk, a read-only medium, no permission."""

    @classmethod
    def of(cls, exc: OSError, path: Path) -> OutputError:
        """One line for a failed write; a full disk says so and names the device."""
        if exc.errno == errno.ENOSPC:
            where = Path(path).absolute()  # "." says nothing of which disk is full
            return cls(f"no space left on {_mount_point(where)} while writing {where}")
        if exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
            return cls(f"cannot write {path}: {exc.strerror} (read-only or not yours)")
        return cls(f"cannot write {path}: {exc.strerror or exc}")


def _mount_point(path: Path) -> str:
    """The mount point holding ``path`` (the device a user would free space on): that of
    the path itself if it exists (a directory may be a mount point), else of the
    nearest existing directory above it."""
    here = Path(path).resolve()
    while not here.exists() and here != here.parent:
        here = here.parent
    while not here.is_mount() and here != here.parent:
        here = here.parent
    return str(here)
