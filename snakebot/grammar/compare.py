"""Two learned grammars side by side: every context, by decreasing distance between them."""

from __future__ import annotations

from dataclasses import dataclass

from snakebot.errors import ConfigError
from snakebot.grammar.learned import Key, LearnedGrammar, table_order, total_variation


@dataclass(frozen=True)
class Comparison:
    """One context of two grammars: both distributions and their distance."""

    key: Key
    first: dict[str, float]
    second: dict[str, float]
    first_level: str  # "context", "context_free" or "uniform" (where the PD comes from)
    second_level: str
    distance: float  # total variation distance between the two


def compare(first: LearnedGrammar, second: LearnedGrammar) -> list[Comparison]:
    """Every context learned by either grammar, by decreasing distance between them.

    A context one grammar did not learn is compared through that grammar's
    fallback (its context-free learned distribution, else uniform).
    """
    if first.context_depth != second.context_depth:
        raise ConfigError(
            f"cannot compare grammars of context depth {first.context_depth} and "
            f"{second.context_depth}"
        )
    keys = sorted(set(first.keys()) | set(second.keys()), key=table_order(first.rules))
    rows = []
    for key in keys:
        expression, context, lhs = key
        p, level_p = first.effective_distribution(expression, context, lhs)
        q, level_q = second.effective_distribution(expression, context, lhs)
        rows.append(Comparison(key, p, q, level_p, level_q, total_variation(p, q)))
    rows.sort(key=lambda c: -c.distance)
    return rows
