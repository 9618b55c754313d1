"""Writing the files of an experiment directory: whole or not at all, and a clear error.

Every file is written aside (``.NAME.tmp``) and renamed over the old one, so a
reader sees the old content or the new, never half; a failed write (a full
disk, a read-only medium) removes the aside file and raises a
:class:`~snakebot.errors.StoreError` that names the file and the cause.
"""

from __future__ import annotations

import json
import os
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


def dump_json(data: Any) -> str:
    return json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n"


def _json_default(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Iterable):
        return list(value)
    raise TypeError(f"not JSON serialisable: {value!r}")
