"""Grammars of strongly typed GP: the rules of Fig. 4, G (context-free) and G* (learned).

``snakebot.bnf`` (package data) holds the rules; :func:`default_rules` reads it.
:class:`ContextFreeGrammar` is G; :class:`~snakebot.grammar.learned.LearnedGrammar`
is G*. Both satisfy the :class:`Grammar` protocol that GP uses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from snakebot.grammar.cfg import (
    EXPRESSIONS,
    HORIZONTAL,
    STATEMENT,
    VERTICAL,
    Alternative,
    ContextFreeGrammar,
    Grammar,
    RuleSet,
    context_free_grammar,
    default_rules,
    load_rules,
    parse_bnf,
    rule_sort_key,
)

if TYPE_CHECKING:
    from snakebot.grammar.learned import LearnedGrammar

__all__ = [
    "EXPRESSIONS",
    "HORIZONTAL",
    "STATEMENT",
    "VERTICAL",
    "Alternative",
    "ContextFreeGrammar",
    "Grammar",
    "LearnedGrammar",
    "RuleSet",
    "context_free_grammar",
    "default_rules",
    "load_grammar",
    "load_rules",
    "parse_bnf",
    "rule_sort_key",
]


def __getattr__(name: str) -> Any:
    # G* needs snakebot.gp, which needs this package: import it on first use.
    if name == "LearnedGrammar":
        from snakebot.grammar.learned import LearnedGrammar

        return LearnedGrammar
    raise AttributeError(f"module 'snakebot.grammar' has no attribute {name!r}")


def load_grammar(path: str | None) -> Grammar:
    """G for ``None``, else the learned grammar G* saved at ``path`` (grammar.json)."""
    if path is None:
        return context_free_grammar()
    from snakebot.grammar.learned import LearnedGrammar

    return LearnedGrammar.load(path)
