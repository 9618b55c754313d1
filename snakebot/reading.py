"""The one reader of every file snakegp reads: a regular file, of bounded size.

A path a user gives may name anything: a FIFO (a read would wait forever), a
device (``/dev/zero`` never ends), a symlink to either, or a file larger than any
snakegp writes. :func:`read_bytes` resolves symlinks, accepts a regular file
only, opens it without blocking and reads at most the limit of its kind
(:data:`LIMITS`), so each of those is a one-line error naming the file.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from snakebot.errors import SnakegpError

#: The largest file of each kind snakegp reads, in bytes: generous for what snakegp
#: writes (a config is a page, a genotype of two trees at the size limit is a few
#: MiB of XML), far below what exhausts memory.
LIMITS: dict[str, int] = {
    "config": 1 << 20,
    "grammar": 1 << 20,
    "genotype": 16 << 20,
    "learned grammar": 256 << 20,
    "json": 256 << 20,
    "text": 64 << 20,
    "operator": 16 << 20,
    "recording": 256 << 20,
    "figure": 256 << 20,
}


def read_bytes(
    path: str | Path, what: str, error: type[SnakegpError] = SnakegpError, kind: str = ""
) -> bytes:
    """The bytes of ``path``, a regular file of at most the limit of ``kind`` (default
    ``what``); ``error`` naming ``what`` and the file otherwise (not found, a
    directory, a FIFO or device, too large, unreadable)."""
    path = Path(path)
    limit = LIMITS[kind or what]
    try:
        real = path.resolve(strict=True)  # a symlink to /dev/zero is /dev/zero
        info = real.stat()
    except FileNotFoundError:
        raise error(f"{path}: no such {what} file") from None
    except (OSError, RuntimeError) as exc:  # a symlink loop is a RuntimeError
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else "a symlink loop"
        raise error(f"{path}: cannot read the {what} file ({reason})") from None
    if stat.S_ISDIR(info.st_mode):
        raise error(f"{path}: is a directory, not a {what} file")
    if not stat.S_ISREG(info.st_mode):
        raise error(f"{path}: is {_kind_of(info.st_mode)}, not a regular {what} file")
    if info.st_size > limit:
        raise error(f"{path}: larger than {_size(limit)}, not a {what} file")
    try:
        # O_NONBLOCK: a FIFO put in the file's place after the check must not block
        fd = os.open(real, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} file ({exc.strerror})") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise error(f"{path}: is not a regular {what} file")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} file ({exc.strerror})") from None
    finally:
        os.close(fd)
    if size > limit:  # it grew while read
        raise error(f"{path}: larger than {_size(limit)}, not a {what} file")
    return b"".join(chunks)


def read_text(
    path: str | Path, what: str, error: type[SnakegpError] = SnakegpError, kind: str = ""
) -> str:
    """The UTF-8 text of ``path`` (:func:`read_bytes`); a byte-order mark, which some
    editors write, is dropped; UTF-16 or other bytes are ``error`` saying so."""
    raw = read_bytes(path, what, error, kind)
    return decode_utf8(raw, path, what, error)


def decode_utf8(
    raw: bytes, path: str | Path, what: str, error: type[SnakegpError] = SnakegpError
) -> str:
    """``raw`` as UTF-8 text without a leading byte-order mark, or ``error``."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        found = "UTF-16 text" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else "not UTF-8 text"
        raise error(f"{path}: {found}; save it as UTF-8 (the encoding a {what} file has)") from None


def _kind_of(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _size(limit: int) -> str:
    return f"{limit >> 20} MiB" if limit >= 1 << 20 else f"{limit >> 10} KiB"
