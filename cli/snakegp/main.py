"""Entry point of the ``snakegp`` command group.

Each command lives in its own module under ``cli/commands`` and is registered
here. User errors (:class:`snakebot.errors.SnakegpError`) become one line on
stderr and exit code 2.
"""

from __future__ import annotations

import sys

import click

from snakebot.errors import SnakegpError


class SnakegpGroup(click.Group):
    """A click group that reports user errors as one line and exit code 2."""

    def invoke(self, ctx: click.Context):  # noqa: D401
        try:
            return super().invoke(ctx)
        except SnakegpError as exc:
            click.echo(f"Error: {exc}", err=True)
            ctx.exit(2)


@click.group(cls=SnakegpGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="snakegp")
def main() -> None:
    """snakegp: evolve, learn a grammar for, and adapt the gaits of a simulated Snakebot."""


def _register() -> None:
    from snakegp.commands import adapt, evolve, report, simulate

    main.add_command(simulate.simulate)
    main.add_command(evolve.evolve)
    main.add_command(adapt.adapt)
    main.add_command(report.report)

    from snakegp.commands import learn_grammar, show_grammar

    main.add_command(learn_grammar.learn_grammar)
    main.add_command(show_grammar.show_grammar)

    from snakegp.commands import analyze, replay

    main.add_command(replay.replay)
    main.add_command(analyze.analyze)

    from snakegp.commands import bench

    main.add_command(bench.bench)


_register()

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
