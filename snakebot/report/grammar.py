"""The tables of a learned grammar G* (Fig. 7's layout) and of two grammars compared."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from snakebot.grammar.compare import Comparison
from snakebot.grammar.learned import Key, LearnedGrammar
from snakebot.report.tables import Column, Table


def context_text(context: Sequence[str]) -> str:
    """A context as the tables print it: its symbols, ``(none)`` when empty."""
    return " ".join(context) if context else "(none)"


def describe(grammar: LearnedGrammar) -> str:
    """G* in one line: where it was learned, its settings, programs, contexts and grammar."""
    source = f" from {grammar.source}" if grammar.source else ""
    return (
        f"G*{source}: context depth {grammar.context_depth}, reward {grammar.reward}, "
        f"smoothing {grammar.smoothing:g}, {len(grammar.programs)} programs, "
        f"{len(grammar.keys())} contexts, over the grammar {origin(grammar)}"
    )


def origin(grammar: LearnedGrammar) -> str:
    """The grammar G* was learned over: ``snakebot.bnf (sha256 67ef744fb407)``."""
    return f"{grammar.rules.name} (sha256 {grammar.rules.digest[:12]})"


def describe_data(grammar: LearnedGrammar) -> dict[str, Any]:
    """What :func:`describe` says, as data."""
    return {
        "source": grammar.source,
        "context_depth": grammar.context_depth,
        "reward": grammar.reward,
        "smoothing": grammar.smoothing,
        "programs": len(grammar.programs),
        "contexts": len(grammar.keys()),
        "grammar": {"name": grammar.rules.name, "sha256": grammar.rules.digest},
    }


def grammar_table(
    grammar: LearnedGrammar,
    keys: Sequence[Key] | None = None,
    distances: dict[Key, float] | None = None,
    title: str | None = None,
) -> Table:
    """The probability distribution table: one row per alternative of each context
    (expression, context, LHS, rule, RHS, ARV, PD, and the distance from uniform TV)."""
    columns = [
        Column("Expression", "expression"),
        Column("Context", "context"),
        Column("LHS", "lhs"),
        Column("Rule", "rule"),
        Column("RHS", "rhs"),
        Column("ARV", "arv", 3),
        Column("PD", "pd"),
    ]
    if distances is not None:
        columns.append(Column("TV", "tv"))
    table = Table(title or describe(grammar), columns)
    order = {key: i for i, key in enumerate(keys)} if keys is not None else None
    entries = [e for e in grammar.entries() if order is None or _key(e) in order]
    if order is not None:
        entries.sort(key=lambda e: order[_key(e)])
    for e in entries:
        cells: list[Any] = [
            e.expression,
            context_text(e.context),
            e.lhs,
            e.rule_id,
            " ".join(e.rhs),
            _arv(e.arv),
            e.pd,
        ]
        if distances is not None:
            cells.append(distances[_key(e)])
        table.add(*cells)
    return table


def comparison_table(
    first: LearnedGrammar, rows: Sequence[Comparison], names: tuple[str, str], title: str
) -> Table:
    """Two grammars per context: both PDs, their difference and the context's distance."""
    table = Table(
        title,
        [
            Column("Expression", "expression"),
            Column("Context", "context"),
            Column("LHS", "lhs"),
            Column("Rule", "rule"),
            Column("RHS", "rhs"),
            Column(names[0], "pd_first"),
            Column("from", "first_level"),
            Column(names[1], "pd_second"),
            Column("from", "second_level"),
            Column("Δ", "delta"),
            Column("TV", "tv"),
        ],
    )
    for row in rows:
        expression, context, lhs = row.key
        for alt in first.rules.alternatives(lhs, expression):
            p = row.first.get(alt.rule_id, 0.0)
            q = row.second.get(alt.rule_id, 0.0)
            table.add(
                expression,
                context_text(context),
                lhs,
                alt.rule_id,
                " ".join(alt.rhs),
                p,
                row.first_level,
                q,
                row.second_level,
                q - p,
                row.distance,
            )
    return table


def records(table: Table) -> list[dict[str, Any]]:
    """The rows as dicts by column key (what ``--json`` prints)."""
    return [
        {c.key: value for c, value in zip(table.columns, row, strict=True)} for row in table.rows
    ]


def _key(entry: Any) -> Key:
    return (entry.expression, entry.context, entry.lhs)


def _arv(value: float) -> int | float:
    return int(value) if float(value).is_integer() else value
