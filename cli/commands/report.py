"""`snakegp report DIR`: rebuild every figure and table of an experiment from its store."""

from __future__ import annotations

from pathlib import Path

import click

from cli.tables import print_evolve_summary
from snakebot.experiment import ExperimentDir
from snakebot.report import build_report


@click.command()
@click.argument("directory", type=click.Path(path_type=Path))
def report(directory: Path) -> None:
    """Rebuild summary.json, tables and figures of DIRECTORY without simulating."""
    exp = ExperimentDir.open(directory)
    summary = build_report(exp)
    if exp.kind == "evolve":
        print_evolve_summary(summary, directory)
    else:
        from cli.tables import print_adapt_summary

        print_adapt_summary(summary, directory)
