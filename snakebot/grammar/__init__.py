"""Grammars of strongly typed GP: the rules of Fig. 4, G (context-free) and G* (learned).

``snakebot.bnf`` (package data) holds the rules; :func:`default_rules` reads it.
:class:`ContextFreeGrammar` is G; :class:`~snakebot.grammar.learned.LearnedGrammar`
is G* (its files: :mod:`~snakebot.grammar.files`; two of them side by side:
:mod:`~snakebot.grammar.compare`). Both satisfy the :class:`Grammar` protocol that
GP uses. Nothing here knows GP trees or experiment directories: G* learns from
programs' derivations (anything with ``sexprs()`` and ``derivation(expression)``).
"""

from __future__ import annotations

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
    counting,
    default_rules,
    load_rules,
    parse_bnf,
    rule_sort_key,
    usage,
)
from snakebot.grammar.files import load_learned_grammar, save_grammar
from snakebot.grammar.learned import LearnedGrammar, SourceProgram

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
    "counting",
    "default_rules",
    "SourceProgram",
    "load_learned_grammar",
    "load_rules",
    "parse_bnf",
    "rule_sort_key",
    "save_grammar",
    "usage",
]
