"""`snakegp top --from DIR`: the hall of fame of an experiment, from its store."""

from __future__ import annotations

import json
from pathlib import Path

import click

from snakegp.options import experiment_from, parse_int


@click.command()
@experiment_from
@click.option("--run", "run_key", metavar="RUN_KEY", help="Only this run (default: all runs).")
@click.option("-k", "count", default="10", show_default=True, metavar="K", help="How many.")
@click.option(
    "--fidelity",
    type=click.Choice(["full", "screen", "all"]),
    default="full",
    show_default=True,
    help="Rank the full-fidelity fitnesses (the recorded results), the screens, or all.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON.")
def top(directory: Path, run_key: str | None, count: str, fidelity: str, as_json: bool) -> None:
    """The K fittest distinct genotypes of a run (or of every run), with the generation
    that first reached that fitness, their fidelity, origin, sizes and expressions.
    Only full-fidelity fitnesses are ranked unless --fidelity says otherwise: a screen
    (one cheap trial) is not comparable with them."""
    from snakebot.report.tables import Column, Table
    from snakebot.results import hall_of_fame
    from snakegp.render import print_table

    rows = hall_of_fame(directory, run_key, parse_int(count, "-k", 1, 100_000), fidelity)
    if as_json:
        click.echo(json.dumps(rows, indent=1))
        return
    table = Table(
        f"{directory}: the {len(rows)} fittest distinct genotypes ({fidelity} fidelity)",
        [
            Column("#", "rank"),
            Column("run", "run_key"),
            Column("gen", "generation"),
            Column("fitness", "fitness"),
            Column("fidelity", "fidelity"),
            Column("origin", "origin"),
            Column("size h/v", "sizes"),
            Column("horizontal", "horizontal"),
            Column("vertical", "vertical"),
        ],
    )
    for r in rows:
        sizes = f"{r['size_h']}/{r['size_v']}"
        table.add(
            r["rank"],
            r["run_key"],
            r["generation"],
            r["fitness"],
            r["fidelity"],
            r["origin"],
            sizes,
            r["horizontal"],
            r["vertical"],
        )
    print_table(table)
