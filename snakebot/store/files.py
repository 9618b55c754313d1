"""Writing the files of an experiment directory: whole or not at all, and a clear error.

Every file is written aside (``.NAME.tmp``) and renamed over the old one, so a
reader sees the old content or the new, never half; a failed write (a full
disk, a read-only medium) removes the aside file and raises a
:class:`~snakebot.errors.StoreError` that names the file and the cause.

A directory is replaced the same way, one mechanism for all (an export, an
experiment under ``--force``): built aside as ``.NAME.new-PID``
(:func:`make_aside`), swapped in by two renames with the old one moved to
``.NAME.old-PID`` (:func:`swap_in`), and what a killed replacement left is undone
by the next one (:func:`recover_siblings`).
"""

from __future__ import annotations

import glob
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
    set: it is filled aside (:func:`make_aside`) and swapped in (:func:`swap_in`), so a
    reader sees the old set or the new, never a mix."""
    new = make_aside(target)
    try:
        fill(new)
        old = swap_in(new, target)
    except BaseException as exc:  # noqa: B036 - a full disk inside fill() too: leave nothing
        shutil.rmtree(new, ignore_errors=True)
        if isinstance(exc, OSError):
            raise OutputError.of(exc, target) from None
        raise
    shutil.rmtree(old, ignore_errors=True)


def aside(target: Path, what: str) -> Path:
    """The name beside ``target`` under which this process builds its replacement
    (``what`` ``new``: ``.NAME.new-PID``) or moves the old one out of the way (``old``)."""
    return target.with_name(f".{target.name}.{what}-{os.getpid()}")


def make_aside(target: Path) -> Path:
    """An empty directory beside ``target`` to build its replacement in
    (``.NAME.new-PID``), made after :func:`recover_siblings` undid what a killed
    replacement left. This process's own ``new`` and ``old`` names hold nothing it
    still needs (it replaces one target at a time): they are cleared."""
    recover_siblings(target)
    new = aside(target, "new")
    for own in (new, aside(target, "old")):
        shutil.rmtree(own, ignore_errors=True)
    new.mkdir(parents=True)
    return new


def swap_in(new: Path, target: Path) -> Path:
    """Put directory ``new`` in place of ``target`` by two renames (``target`` to
    ``.NAME.old-PID``, ``new`` to ``target``), the first undone if the second fails
    (an OSError, raised). Returns where the old ``target`` now lies, for the caller
    to remove once it is done with it. A kill between the renames is undone by the
    next :func:`recover_siblings`."""
    old = aside(target, "old")
    if target.exists():
        target.rename(old)
    try:
        new.rename(target)
    except BaseException:
        if old.exists() and not target.exists():
            old.rename(target)
        raise
    return old


def recover_siblings(target: Path) -> None:
    """Undo what a killed replacement of ``target`` left beside it (the ``.NAME.new-PID``
    and ``.NAME.old-PID`` of a process that is gone, :func:`process_alive`): a
    replacement half built is removed; the old ``target`` moved aside is put back if
    nothing is in its place (killed between the two renames), else removed."""
    if not target.parent.is_dir():
        return
    for sibling in target.parent.glob(f".{glob.escape(target.name)}.*-*"):
        what, _, pid = sibling.name[len(target.name) + 2 :].rpartition("-")
        if what not in ("new", "old") or not pid.isdigit() or process_alive(int(pid)):
            continue
        if what == "old" and not target.exists() and not target.is_symlink():
            sibling.rename(target)
        elif sibling.is_symlink() or not sibling.is_dir():
            sibling.unlink()
        else:
            shutil.rmtree(sibling, ignore_errors=True)


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` may still use what it left beside a target. This
    process counts as alive: what it left under its own pid may be a replacement it
    is still building (an experiment made aside until its first commit,
    ``ExperimentDir.settle``), so recovery never removes it from under itself."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: alive
        return True
    return True


def dump_json(data: Any) -> str:
    """``data`` as the JSON files of an experiment are written: indented, keys in their
    order, paths as strings, ending with a newline."""
    return json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n"


def _json_default(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Iterable):
        return list(value)
    raise TypeError(f"not JSON serialisable: {value!r}")
