"""`snakegp report --from DIR`: rebuild every figure and table of an experiment from its store."""

from __future__ import annotations

from pathlib import Path

import click

from snakegp.options import experiment_from


@click.command()
@experiment_from
@click.option(
    "--html",
    is_flag=True,
    help="Also write DIR/report.html: one self-contained page (figures, tables, programs, "
    "animations) that opens from disk.",
)
@click.option(
    "--animations/--no-animations",
    default=True,
    show_default=True,
    help="With --html: first render the missing DIR/animations/RUN.gif and gait analysis.",
)
def report(directory: Path, html: bool, animations: bool) -> None:
    """Rebuild summary.json, tables, figures and programs.md of an experiment (--from
    DIR) without simulating."""
    from snakebot.report import write_reports
    from snakebot.report.adapt import extension_table, recovery_table, sweep_stats
    from snakebot.report.evolve import runs_table
    from snakebot.store.directory import ExperimentDir
    from snakegp.render import print_adapt_summary, print_evolve_summary

    with ExperimentDir.open(directory, check=True) as exp:
        # an adapt experiment's statistics once, for its files and the console's tables
        stats = sweep_stats(exp) if exp.kind == "adapt" else None
        summary, written = write_reports(exp, html, animations, echo=click.echo, stats=stats)
        if stats is None:
            print_evolve_summary(runs_table(exp), summary, directory)
        else:
            fh, levels = stats
            beyond = extension_table(levels)
            print_adapt_summary(
                recovery_table(levels, fh), summary, directory, [beyond] if beyond else []
            )
    for path in written:
        click.echo(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
