"""Writing the files of an experiment directory: whole or not at all, and a clear error.

Every file is written aside (``.NAME.tmp``) and renamed over the old one, so a
reader sees the old content or the new, never half; a failed write (a full
disk, a read-only medium) removes the aside file and raises a
:class:`~snakebot.errors.StoreError` that names the file and the cause.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import IO, Any

from snakebot.errors import OutputError


def write_atomic(path: Path, text: str) -> None:
    """Write a text file so that readers see the old or the new content, never half."""
    write_with(path, lambda fh: fh.write(text.encode("utf-8")))


def write_with(path: Path, write: Callable[[IO[bytes]], Any]) -> None:
    """Write ``path`` with ``write(binary file)`` aside, then rename it into place."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        tmp.replace(path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError.of(exc, path) from None


def replace_directory(target: Path, fill: Callable[[Path], Any]) -> None:
    """Make ``target`` a directory holding exactly what ``fill(directory)`` writes, as one
    set: it is filled aside (``.NAME.new-PID``) and swapped in by two renames, so a
    reader sees the old set or the new, never a mix. What a killed swap left beside
    ``target`` is removed first."""
    parent, name = target.parent, target.name
    for stale in [*parent.glob(f".{name}.new-*"), *parent.glob(f".{name}.old-*")]:
        if not _alive(stale.name.rpartition("-")[2]):
            shutil.rmtree(stale, ignore_errors=True)
    new = parent / f".{name}.new-{os.getpid()}"
    old = parent / f".{name}.old-{os.getpid()}"
    try:
        shutil.rmtree(new, ignore_errors=True)
        new.mkdir(parents=True)
        fill(new)
        if target.exists():
            target.rename(old)
        new.rename(target)
    except BaseException as exc:  # noqa: B036 - a full disk inside fill() too: leave nothing
        if old.exists() and not target.exists():
            old.rename(target)
        shutil.rmtree(new, ignore_errors=True)
        if isinstance(exc, OSError):
            raise OutputError.of(exc, target) from None
        raise
    shutil.rmtree(old, ignore_errors=True)


def _alive(pid: str) -> bool:
    try:
        os.kill(int(pid), 0)
    except (ValueError, ProcessLookupError):
        return False
    except PermissionError:
        return True
    return int(pid) != os.getpid()


def dump_json(data: Any) -> str:
    return json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n"


def _json_default(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Iterable):
        return list(value)
    raise TypeError(f"not JSON serialisable: {value!r}")
