"""Grammar files: the BNF of an experiment's programs, checked for everything GP assumes.

The paper's Fig. 4 (the packaged ``snakebot.bnf``) is the default; config key
``grammar_file`` (``--grammar-file``) names another. :func:`load_grammar_file` reads one
and refuses, in one line naming the file and line, what the GP code could not
use: a syntax error, a duplicate rule id, an unreachable rule, recursion with no
way out, a start rule other than ``GP ::= STM``, a statement not of the shapes
the readers and writers know (:class:`~snakebot.gp.formats.Codec`), a symbol the
phenotype cannot evaluate, ADF outside the vertical expression
(:func:`~snakebot.gp.phenotype.check_meanings`).

An experiment keeps the grammar it was made with in its store (and a copy,
``grammar.bnf``, that its config.yaml names); reading it from there is the
experiments' job (:mod:`snakebot.experiments.grammars`): the GP layer reads files,
never a store, so the evolution loop runs without one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from snakebot.config import ExperimentConfig
from snakebot.gp.formats import codec
from snakebot.gp.functions import bind_functions, bound_functions
from snakebot.gp.phenotype import check_meanings
from snakebot.grammar.cfg import RuleSet, default_rules, parse_bnf, read_bnf

#: Symbol -> the function of one's own it means (snakebot.gp.functions).
Functions = Mapping[str, Any]


def checked_rules(rules: RuleSet, functions: Functions | None = None) -> RuleSet:
    """``rules`` (with ``functions`` bound), once GP's readers, writers and evaluator are
    known to accept them."""
    rules = bind_functions(rules, functions or {})
    codec(rules)
    check_meanings(rules)
    return rules


def load_grammar_file(path: str | Path, functions: Functions | None = None) -> RuleSet:
    """The checked rules of a BNF file, its own function symbols bound to ``functions``."""
    path = Path(path)
    return checked_rules(parse_bnf(read_bnf(path), source=str(path), name=path.name), functions)


def config_rules(
    config: ExperimentConfig,
    load: Callable[[Path, Functions], RuleSet] = load_grammar_file,
    functions: Functions | None = None,
) -> RuleSet:
    """The grammar a config names (the packaged Fig. 4 for ``grammar_file: ""``), its
    file read with ``load`` and its ``grammar_functions`` bound (imported only when a
    program is evaluated), then ``functions`` (symbol -> a Python callable)."""
    functions = {**bound_functions(config.grammar_functions), **(functions or {})}
    if not config.grammar_file:
        return checked_rules(default_rules(), functions) if functions else default_rules()
    return load(Path(config.grammar_file), functions)
