"""Errors that mean "the user gave us something wrong".

The CLI turns any :class:`SnakegpError` into one line on stderr and exit code 2,
without a traceback. Library code raises these (or ``ValueError`` subclasses of
them) for bad configs, files, expressions and damage indices; anything else is a
bug and is allowed to show its traceback.
"""

from __future__ import annotations


class SnakegpError(Exception):
    """Base class of every user-facing error of snakegp."""


class ConfigError(SnakegpError, ValueError):
    """A config file or option is missing, malformed, or out of range."""


class GenotypeError(SnakegpError, ValueError):
    """A genotype (S-expression, XML, .sexp file) cannot be parsed or is not derivable."""


class StoreError(SnakegpError):
    """An experiment directory is missing, incompatible, or already holds an experiment."""


class DamageError(SnakegpError, ValueError):
    """A damaged-segment specification is malformed or out of range."""


class ExecutionError(SnakegpError):
    """The evaluation backend cannot be set up (e.g. an unreachable Dask scheduler)."""


class MediaError(SnakegpError):
    """An animation cannot be written: unknown file type, or no encoder (ffmpeg) for it."""
