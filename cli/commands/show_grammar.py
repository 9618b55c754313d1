"""`snakegp show-grammar`: print a learned grammar, its most biased contexts, or a comparison."""

from __future__ import annotations

import json

import click

from cli.commands.learn_grammar import parse_int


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
    from snakebot.grammar.display import (
        comparison_rows,
        comparison_table,
        console,
        describe,
        describe_data,
        grammar_rows,
        grammar_table,
    )
    from snakebot.grammar.learned import LearnedGrammar, compare

    grammar = LearnedGrammar.load(file)
    n = parse_int(top, "--top", 1, 10**9) if top is not None else None
    screen = console()
    if other is not None:
        second = LearnedGrammar.load(other)
        rows = compare(grammar, second)
        if n is not None:
            rows = rows[:n]
        if as_json:
            diff = {"first": file, "second": other, "rows": comparison_rows(grammar, rows)}
            click.echo(json.dumps(diff, indent=1))
            return
        title = (
            f"{file} vs {other}: {len(rows)} contexts by total variation distance "
            "((cf): context-free fallback, (u): uniform)"
        )
        screen.print(comparison_table(grammar, rows, ("PD 1", "PD 2"), title))
        return
    keys, distances, title = None, None, describe(grammar)
    if n is not None:
        ranked = grammar.most_biased(n)
        keys, distances = [key for key, _tv in ranked], dict(ranked)
        title += f"; the {len(keys)} furthest from uniform"
    if as_json:
        data: dict[str, object] = dict(describe_data(grammar))
        data["rows"] = grammar_rows(grammar, keys, distances)
        click.echo(json.dumps(data, indent=1))
        return
    screen.print(grammar_table(grammar, keys, distances, title=title))
