"""Option parsers shared by several commands."""

from __future__ import annotations

import click

from snakebot.errors import DamageError


def parse_int_list(text: str | None, what: str) -> tuple[int, ...]:
    """'3,7,11' -> (3, 7, 11); a clear DamageError for anything else."""
    if text is None or text.strip() == "":
        return ()
    out = []
    for part in text.split(","):
        part = part.strip()
        try:
            out.append(int(part))
        except ValueError:
            raise DamageError(
                f"{what}: '{part}' is not an integer (expected e.g. 3,7,11)"
            ) from None
    return tuple(out)


def parse_floats(text: str, count: int, what: str) -> tuple[float, ...]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != count:
        raise click.BadParameter(
            f"expected {count} comma-separated numbers, got {len(parts)}", param_hint=what
        )
    try:
        return tuple(float(p) for p in parts)
    except ValueError:
        raise click.BadParameter(
            f"'{text}' has a value that is not a number", param_hint=what
        ) from None
