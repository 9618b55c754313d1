"""Option parsers shared by several commands."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

import click

from snakebot.errors import DamageError

if TYPE_CHECKING:
    from snakebot.gp import Genotype

F = TypeVar("F", bound=Callable[..., Any])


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


# -- a gait to run: a genotype file or two expressions, a damage, a config ---------------

_GENOTYPE_OPTIONS = [
    click.option(
        "--program",
        type=click.Path(dir_okay=False),
        metavar="FILE",
        help="A genotype file (.xml or .sexp).",
    ),
    click.option("--horizontal", metavar="SEXPR", help="Horizontal actuator (pitch) expression."),
    click.option("--vertical", metavar="SEXPR", help="Vertical actuator (yaw) expression."),
]

_TRIAL_OPTIONS = [
    click.option("--damaged", metavar="S,S,...", help="Damaged segments (their joints go limp)."),
    click.option(
        "--config",
        "config_path",
        type=click.Path(dir_okay=False),
        metavar="YAML",
        help="Take the physics settings from this experiment config.",
    ),
]


def _apply(options: Sequence[Callable[[Any], Any]], command: F) -> F:
    for option in reversed(options):  # the first listed comes first in --help
        command = option(command)
    return command


def genotype_options(command: F) -> F:
    """--program FILE, --horizontal SEXPR, --vertical SEXPR (see :func:`genotype_from`)."""
    return _apply(_GENOTYPE_OPTIONS, command)


def trial_options(command: F) -> F:
    """--damaged S,S,... and --config YAML."""
    return _apply(_TRIAL_OPTIONS, command)


def genotype_given(program: str | None, horizontal: str | None, vertical: str | None) -> bool:
    return program is not None or horizontal is not None or vertical is not None


def genotype_from(program: str | None, horizontal: str | None, vertical: str | None) -> Genotype:
    """The genotype of --program, or of --horizontal and --vertical (both needed)."""
    from snakebot.gp import genotype_from_sexprs, load_genotype

    if program is not None:
        if horizontal is not None or vertical is not None:
            raise click.UsageError("give --program or --horizontal/--vertical, not both")
        return load_genotype(program)
    if horizontal is None or vertical is None:
        raise click.UsageError("--horizontal and --vertical go together")
    return genotype_from_sexprs(horizontal, vertical)
