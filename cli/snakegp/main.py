"""Entry point of the ``snakegp`` command group.

Each command lives in its own module under ``snakegp/commands`` and is
registered here (:data:`COMMANDS`), imported when it runs. What goes wrong
reaches the user as one line on stderr:

- a user error (:class:`snakebot.errors.SnakegpError`) or a usage error (an
  unknown option, a missing argument): ``Error: ...``, exit code 2;
- Ctrl-C (SIGINT): what is kept and the command that continues, exit code 130
  (128 + SIGINT); before anything is committed, that nothing was saved (what the
  command had begun to write is removed).
"""

from __future__ import annotations

import sys

#: What Ctrl-C says before the command has an Interruption (or while Python starts,
#: when nothing can be imported: so it is a plain string here, not the library's).
INTERRUPTED_STARTING = "Interrupted while starting: nothing was done"

try:  # every import: Ctrl-C can come during any of them
    import errno
    from pathlib import Path
    from typing import TYPE_CHECKING, Any

    import click
    from click.exceptions import NoArgsIsHelpError

    from snakebot.errors import OutputError, SnakegpError

    if TYPE_CHECKING:
        from snakebot.store.interruption import Interruption
except KeyboardInterrupt:  # Ctrl-C while Python starts: one line, not a traceback
    sys.stderr.write(INTERRUPTED_STARTING + "\n")
    raise SystemExit(130) from None

#: The exit code of an interrupted command (the shell's 128 + SIGINT).
INTERRUPTED = 130
#: What a file system says of a path a user gave: one line, not a traceback.
FILE_SYSTEM_ERRORS = frozenset(
    {
        errno.ENAMETOOLONG,
        errno.EROFS,
        errno.EACCES,
        errno.EPERM,
        errno.ENOSPC,
        errno.EDQUOT,
        errno.ENOTDIR,
        errno.ELOOP,
        errno.EISDIR,
        errno.EEXIST,
    }
)


class SnakegpGroup(click.Group):
    """A click group whose every failure is one line on stderr."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except SnakegpError as exc:
            click.echo(f"Error: {exc}", err=True)
            ctx.exit(2)
        except OSError as exc:  # the file system refused a path (too long, read-only, ...)
            if exc.errno not in FILE_SYSTEM_ERRORS:
                raise
            path = Path(exc.filename or ".")
            written = exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES)
            message = OutputError.of(exc, path) if written else f"{path}: {exc.strerror}"
            click.echo(f"Error: {message}", err=True)
            ctx.exit(2)

    def main(self, *args: Any, standalone_mode: bool = True, **kwargs: Any) -> Any:  # type: ignore[override]
        _tolerant_streams()
        interruption: Interruption | None = None
        try:
            try:
                # what Ctrl-C says and cleans (a command tells it: options.set_resume_hint)
                from snakebot.store.interruption import Interruption

                interruption = Interruption()
                kwargs.setdefault("obj", interruption)
                code = super().main(*args, standalone_mode=False, **kwargs)  # type: ignore[call-overload]
            except Exception as exc:  # Ctrl-C while a command's module is imported
                if not _by_ctrl_c(exc):
                    raise
                raise KeyboardInterrupt from None
        except NoArgsIsHelpError as exc:  # `snakegp` alone: the help, as a request
            click.echo(exc.ctx.get_help() if exc.ctx else "")
            code = 0
        except click.UsageError as exc:
            where = f" (see `{exc.ctx.command_path} --help`)" if exc.ctx else ""
            click.echo(f"Error: {exc.format_message()}{where}", err=True)
            code = 2
        except click.ClickException as exc:
            click.echo(f"Error: {exc.format_message()}", err=True)
            code = exc.exit_code
        except (click.Abort, KeyboardInterrupt):
            click.echo(_interrupted_message(interruption), err=True)
            code = INTERRUPTED
        if not standalone_mode:
            return code
        sys.exit(code if isinstance(code, int) else 0)


def _interrupted_message(interruption: Interruption | None) -> str:
    """What an interrupted command says (its :class:`Interruption`'s message). Ctrl-C
    may have come before there was one, or while a module its message imports was half
    imported (importing it again then fails): the command was still starting, so
    nothing was done."""
    if interruption is None:
        return INTERRUPTED_STARTING
    try:
        return interruption.message()
    except Exception:  # a module left half-initialised by the interrupt
        return INTERRUPTED_STARTING


def _tolerant_streams() -> None:
    """A console that cannot encode a character (PYTHONIOENCODING=ascii and a path
    named in another script) shows it escaped: what was done must not end in a
    UnicodeEncodeError after the work is saved."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            try:
                reconfigure(errors="backslashreplace")
            except (ValueError, OSError):  # a stream that cannot change: leave it
                pass


def _by_ctrl_c(exc: BaseException | None) -> bool:
    """Whether ``exc`` was caused by Ctrl-C (an import interrupted in a ``__set_name__``
    surfaces as a RuntimeError caused by the KeyboardInterrupt)."""
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


#: Every command: its name, "module:attribute" and the line ``snakegp --help`` shows
#: (the start of its help). A command's module is imported only when the command runs
#: (click's LazyGroup pattern), so ``snakegp --help`` imports neither scipy nor
#: matplotlib; tests/test_cli_lazy.py checks each line against the command's help.
COMMANDS: dict[str, tuple[str, str]] = {
    "simulate": (
        "snakegp.commands.simulate:simulate",
        "Simulate a gait and print fitness, displacement, direction and gait class.",
    ),
    "evolve": (
        "snakegp.commands.evolve:evolve",
        "Evolve Snakebot gaits with strongly typed GP from the grammar G.",
    ),
    "learn-grammar": (
        "snakegp.commands.learn_grammar:learn_grammar",
        "Learn the probability distribution table of G* (paper Section 3.2...",
    ),
    "show-grammar": (
        "snakegp.commands.show_grammar:show_grammar",
        "Print the probability distribution table of a learned grammar...",
    ),
    "adapt": (
        "snakegp.commands.adapt:adapt",
        "Adapt the healthy best-of-run gaits to damaged bodies, with G and with G*...",
    ),
    "report": (
        "snakegp.commands.report:report",
        "Rebuild summary.json, tables, figures and programs.md of an experiment...",
    ),
    "export": (
        "snakegp.commands.export:export",
        "Write runs, generations, individuals and trials as tidy tables...",
    ),
    "top": (
        "snakegp.commands.top:top",
        "The K fittest distinct genotypes of a run (or of every run)...",
    ),
    "replay": (
        "snakegp.commands.replay:replay",
        "Simulate one trial (or load a recorded best-of-run) and write an animation...",
    ),
    "analyze": (
        "snakegp.commands.analyze:analyze",
        "Measure gaits as the paper's Figure 3 does...",
    ),
    "bench": ("snakegp.commands.bench:bench", "Time the fixed benchmark population..."),
    "reproduce": (
        "snakegp.commands.reproduce:reproduce_command",
        "Run the healthy experiment, learn G*, run the adaptation sweep...",
    ),
    "config": (
        "snakegp.commands.config:config",
        "Print the resolved config as YAML (every key, defaults filled in) and exit.",
    ),
}


class LazyGroup(SnakegpGroup):
    """Commands imported on first use; ``--help`` lists them from :data:`COMMANDS`."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS:
            return None
        command = load_command(cmd_name)
        from snakebot.store.interruption import Interruption

        if isinstance(ctx.obj, Interruption):  # loaded: from now on, the command's work
            ctx.obj.starting = False
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        # click's own would import every command for its short help
        with formatter.section("Commands"):
            formatter.write_dl([(name, short) for name, (_, short) in COMMANDS.items()])


def load_command(name: str) -> click.Command:
    """The click command ``name`` of :data:`COMMANDS`, importing its module."""
    import importlib

    module, attribute = COMMANDS[name][0].split(":")
    command = getattr(importlib.import_module(module), attribute)
    assert isinstance(command, click.Command) and command.name == name, name
    return command


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="snakegp")
def main() -> None:
    """snakegp: evolve, learn a grammar for, and adapt the gaits of a simulated Snakebot."""


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
