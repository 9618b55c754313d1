"""`snakegp show-grammar`: print a learned grammar, its most biased contexts, or a comparison."""

from __future__ import annotations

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
def show_grammar(file: str, top: str | None, other: str | None) -> None:
    """Print the probability distribution table of a learned grammar (grammar.json)."""
    from snakebot.grammar.display import comparison_table, console, describe, grammar_table
    from snakebot.grammar.learned import LearnedGrammar, compare

    grammar = LearnedGrammar.load(file)
    n = parse_int(top, "--top", 1, 10**9) if top is not None else None
    screen = console()
    if other is not None:
        second = LearnedGrammar.load(other)
        rows = compare(grammar, second)
        if n is not None:
            rows = rows[:n]
        title = (
            f"{file} vs {other}: {len(rows)} contexts by total variation distance "
            "((cf): context-free fallback, (u): uniform)"
        )
        screen.print(comparison_table(grammar, rows, ("PD 1", "PD 2"), title))
        return
    if n is not None:
        ranked = grammar.most_biased(n)
        keys = [key for key, _tv in ranked]
        screen.print(
            grammar_table(
                grammar, keys, dict(ranked),
                title=f"{describe(grammar)}; the {len(keys)} furthest from uniform",
            )
        )  # fmt: skip
        return
    screen.print(grammar_table(grammar, title=describe(grammar)))
