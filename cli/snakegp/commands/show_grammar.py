"""`snakegp show-grammar`: print a learned grammar, its most biased contexts, or a comparison."""

from __future__ import annotations

import json

import click

from snakebot.errors import ConfigError
from snakegp.options import parse_int


@click.command("show-grammar")
@click.argument("file", metavar="FILE")
@click.option(
    "--top",
    "top",
    metavar="N",
    help="Only the N contexts furthest from uniform (total variation distance).",
)
@click.option(
    "--compare",
    "other",
    metavar="FILE2",
    help="Show the difference FILE2 - FILE per context, largest first.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON, not as a table.")
def show_grammar(file: str, top: str | None, other: str | None, as_json: bool) -> None:
    """Print the probability distribution table of a learned grammar (grammar.json)."""
    from snakebot.grammar import load_learned_grammar
    from snakebot.grammar.compare import compare
    from snakebot.report.grammar import (
        comparison_table,
        describe_data,
        grammar_table,
        origin,
        records,
    )
    from snakebot.report.tables import Table
    from snakegp.render import print_table

    grammar = load_learned_grammar(file)
    n = parse_int(top, "--top", 1, 10**9) if top is not None else None
    head: dict[str, object]
    if other is not None:
        second = load_learned_grammar(other)
        if second.rules.digest != grammar.rules.digest:
            raise ConfigError(
                f"{other} was learned over the grammar {second.rules.name} and {file} over "
                f"{grammar.rules.name}: tables over different grammars have no rules in "
                "common to compare"
            )
        rows = compare(grammar, second)
        if n is not None:
            rows = rows[:n]
        title = (
            f"{file} vs {other}: {len(rows)} contexts by total variation distance "
            "(from: the context's own PD, context_free or uniform fallback), over the "
            f"grammar {origin(grammar)}"
        )
        table: Table = comparison_table(grammar, rows, ("PD 1", "PD 2"), title)
        head = {"first": file, "second": other, "grammar": describe_data(grammar)["grammar"]}
    else:
        keys = distances = None
        if n is not None:
            ranked = grammar.most_biased(n)
            keys, distances = [key for key, _tv in ranked], dict(ranked)
        table = grammar_table(grammar, keys, distances)
        if n is not None:
            table.title += f"; the {n} furthest from uniform"
        head = describe_data(grammar)
    if as_json:
        click.echo(json.dumps({**head, "rows": records(table)}, indent=1))
    else:
        print_table(table, group_columns=3)
