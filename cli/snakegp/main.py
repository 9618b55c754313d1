"""Entry point of the ``snakegp`` command group.

Each command lives in its own module under ``snakegp/commands`` and is
registered here. What goes wrong reaches the user as one line on stderr:

- a user error (:class:`snakebot.errors.SnakegpError`) or a usage error (an
  unknown option, a missing argument): ``Error: ...``, exit code 2;
- Ctrl-C (SIGINT): what is kept and the command that continues, exit code 130
  (128 + SIGINT).
"""

from __future__ import annotations

import sys
from typing import Any

import click

from snakebot.errors import SnakegpError
from snakegp.options import resume_hint

#: The exit code of an interrupted command (the shell's 128 + SIGINT).
INTERRUPTED = 130


class SnakegpGroup(click.Group):
    """A click group whose every failure is one line on stderr."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except SnakegpError as exc:
            click.echo(f"Error: {exc}", err=True)
            ctx.exit(2)

    def main(self, *args: Any, standalone_mode: bool = True, **kwargs: Any) -> Any:  # type: ignore[override]
        try:
            code = super().main(*args, standalone_mode=False, **kwargs)  # type: ignore[call-overload]
        except click.UsageError as exc:
            where = f" (see `{exc.ctx.command_path} --help`)" if exc.ctx else ""
            click.echo(f"Error: {exc.format_message()}{where}", err=True)
            code = 2
        except click.ClickException as exc:
            click.echo(f"Error: {exc.format_message()}", err=True)
            code = exc.exit_code
        except (click.Abort, KeyboardInterrupt):
            hint = resume_hint()
            more = f"; continue with: {hint}" if hint else ""
            click.echo(f"Interrupted: every committed generation is kept{more}", err=True)
            code = INTERRUPTED
        if not standalone_mode:
            return code
        sys.exit(code if isinstance(code, int) else 0)


@click.group(cls=SnakegpGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="snakegp")
def main() -> None:
    """snakegp: evolve, learn a grammar for, and adapt the gaits of a simulated Snakebot."""


def _register() -> None:
    from snakegp.commands import (
        adapt,
        analyze,
        bench,
        evolve,
        export,
        learn_grammar,
        replay,
        report,
        reproduce,
        show_grammar,
        simulate,
        top,
    )

    for command in (
        simulate.simulate, evolve.evolve, learn_grammar.learn_grammar,
        show_grammar.show_grammar, adapt.adapt, report.report, export.export, top.top,
        replay.replay, analyze.analyze, bench.bench, reproduce.reproduce_command,
    ):  # fmt: skip
        main.add_command(command)


_register()

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
