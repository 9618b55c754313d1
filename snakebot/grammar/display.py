"""Rich tables of learned grammars (Fig. 7 layout), for the CLI."""

from __future__ import annotations

from collections.abc import Sequence

from rich.console import Console
from rich.table import Table

from snakebot.grammar.learned import Comparison, Entry, Key, LearnedGrammar


def console() -> Console:
    """A console on stdout; 120 columns when stdout is not a terminal."""
    c = Console()
    return c if c.is_terminal else Console(width=120)


def context_text(context: Sequence[str]) -> str:
    return " ".join(context) if context else "(none)"


def _arv_text(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else f"{value:.3f}"


def describe(grammar: LearnedGrammar) -> str:
    source = f" from {grammar.source}" if grammar.source else ""
    return (
        f"G*{source}: context depth {grammar.context_depth}, reward {grammar.reward}, "
        f"smoothing {grammar.smoothing:g}, {len(grammar.programs)} programs, "
        f"{len(grammar.keys())} contexts"
    )


def describe_data(grammar: LearnedGrammar) -> dict[str, object]:
    """What :func:`describe` says, as data."""
    return {
        "source": grammar.source,
        "context_depth": grammar.context_depth,
        "reward": grammar.reward,
        "smoothing": grammar.smoothing,
        "programs": len(grammar.programs),
        "contexts": len(grammar.keys()),
    }


def grammar_rows(
    grammar: LearnedGrammar,
    keys: Sequence[Key] | None = None,
    distances: dict[Key, float] | None = None,
) -> list[dict[str, object]]:
    """The rows of :func:`grammar_table` as data: one per alternative of each context."""
    order = {key: i for i, key in enumerate(keys)} if keys is not None else None
    entries = [e for e in grammar.entries() if order is None or _key(e) in order]
    if order is not None:
        entries.sort(key=lambda e: order[_key(e)])
    rows = []
    for e in entries:
        key = _key(e)
        row: dict[str, object] = {
            "expression": e.expression, "context": list(e.context), "lhs": e.lhs,
            "rule": e.rule_id, "rhs": list(e.rhs), "arv": e.arv, "pd": e.pd,
        }  # fmt: skip
        if distances is not None:
            row["tv"] = distances[key]
        rows.append(row)
    return rows


def _key(entry: Entry) -> Key:
    return (entry.expression, entry.context, entry.lhs)


def comparison_rows(first: LearnedGrammar, rows: Sequence[Comparison]) -> list[dict[str, object]]:
    """The rows of :func:`comparison_table` as data."""
    out: list[dict[str, object]] = []
    for row in rows:
        expression, context, lhs = row.key
        for alt in first.rules.alternatives(lhs, expression):
            p = row.first.get(alt.rule_id, 0.0)
            q = row.second.get(alt.rule_id, 0.0)
            out.append({
                "expression": expression, "context": list(context), "lhs": lhs,
                "rule": alt.rule_id, "rhs": list(alt.rhs), "pd_first": p, "pd_second": q,
                "delta": q - p, "tv": row.distance,
                "first_level": row.first_level, "second_level": row.second_level,
            })  # fmt: skip
    return out


def grammar_table(
    grammar: LearnedGrammar,
    keys: Sequence[Key] | None = None,
    distances: dict[Key, float] | None = None,
    title: str | None = None,
) -> Table:
    """The probability distribution table: expression, context, LHS, RHS, ARV, PD."""
    table = Table(title=title, show_lines=False)
    for name, justify in [
        ("Expression", "left"), ("Context", "left"), ("LHS", "left"), ("Rule", "left"),
        ("RHS", "left"), ("ARV", "right"), ("PD", "right"),
    ]:  # fmt: skip
        table.add_column(name, justify=justify)  # type: ignore[arg-type]
    if distances is not None:
        table.add_column("TV", justify="right")
    wanted = list(keys) if keys is not None else grammar.keys()
    by_key: dict[Key, list] = {}
    for entry in grammar.entries():
        by_key.setdefault((entry.expression, entry.context, entry.lhs), []).append(entry)
    for key in wanted:
        rows = by_key.get(key, [])
        for i, e in enumerate(rows):
            cells = [
                e.expression if i == 0 else "",
                context_text(e.context) if i == 0 else "",
                e.lhs if i == 0 else "",
                e.rule_id,
                " ".join(e.rhs),
                _arv_text(e.arv),
                f"{e.pd:.2f}",
            ]
            if distances is not None:
                cells.append(f"{distances[key]:.2f}" if i == 0 else "")
            table.add_row(*cells, end_section=i == len(rows) - 1)
    return table


def comparison_table(
    first: LearnedGrammar, rows: Sequence[Comparison], names: tuple[str, str], title: str
) -> Table:
    table = Table(title=title)
    for name in ("Expression", "Context", "LHS", "Rule", "RHS", names[0], names[1], "Δ", "TV"):
        table.add_column(name, justify="right" if name in (*names, "Δ", "TV") else "left")
    marks = {"context": "", "context_free": " (cf)", "uniform": " (u)"}
    for row in rows:
        expression, context, lhs = row.key
        alts = first.rules.alternatives(lhs, expression)
        for i, alt in enumerate(alts):
            p = row.first.get(alt.rule_id, 0.0)
            q = row.second.get(alt.rule_id, 0.0)
            table.add_row(
                expression if i == 0 else "",
                context_text(context) if i == 0 else "",
                lhs if i == 0 else "",
                alt.rule_id,
                " ".join(alt.rhs),
                f"{p:.2f}{marks[row.first_level] if i == 0 else ''}",
                f"{q:.2f}{marks[row.second_level] if i == 0 else ''}",
                f"{q - p:+.2f}",
                f"{row.distance:.2f}" if i == 0 else "",
                end_section=i == len(alts) - 1,
            )
    return table
