"""An experiment's grammar: the copy its store keeps, read back.

An experiment made with a grammar file keeps the text in its store (and a copy,
``DIR/grammar.bnf``, that DIR/config.yaml names). Everything that reads an
experiment's programs reads them with :func:`experiment_rules`, and a config that
names an experiment's own ``grammar.bnf`` is read from that experiment's store,
so a grammar file edited or deleted later changes nothing.
"""

from __future__ import annotations

from pathlib import Path

from snakebot.config import ExperimentConfig
from snakebot.errors import StoreError
from snakebot.gp.functions import bind_functions, bound_functions
from snakebot.gp.language import Functions, checked_rules, config_rules, load_grammar_file
from snakebot.grammar.cfg import RuleSet, default_rules, rules_from_text
from snakebot.store.database import DB_NAME
from snakebot.store.directory import GRAMMAR_NAME, ExperimentDir, GrammarCopy, config_from_text


def load_kept_grammar_file(path: str | Path, functions: Functions | None = None) -> RuleSet:
    """The checked rules of a BNF file; the copy in an experiment directory
    (``DIR/grammar.bnf``, what DIR/config.yaml names) is read from that experiment's
    store, where it cannot have changed."""
    path = Path(path)
    if path.name == GRAMMAR_NAME and (path.parent / DB_NAME).is_file():
        try:
            with ExperimentDir.open(path.parent) as exp:
                kept = exp.grammar_copy()
        except StoreError:
            kept = None
        if kept is not None:
            return checked_rules(_rules_of(kept, path.parent), functions)
    return load_grammar_file(path, functions)


def configured_rules(config: ExperimentConfig, functions: Functions | None = None) -> RuleSet:
    """The grammar a config names, an experiment's own copy read from its store; with
    ``functions`` (symbol -> callable) bound besides the config's own."""
    return config_rules(config, load_kept_grammar_file, functions)


def grammar_copy(rules: RuleSet) -> GrammarCopy | None:
    """What an experiment made with ``rules`` keeps of them (None: the packaged grammar,
    given by default; the Fig. 4 file given by name is kept like any other file)."""
    if rules is default_rules() or rules.text is None:
        return None
    return GrammarCopy(rules.name, rules.text, rules.digest)


def experiment_rules(exp: ExperimentDir | str | Path) -> RuleSet:
    """The grammar an experiment was made with (its store's copy; the packaged one for
    an experiment that kept none)."""
    if not isinstance(exp, ExperimentDir):
        with ExperimentDir.open(Path(exp)) as opened:
            return experiment_rules(opened)
    kept = exp.grammar_copy()
    rules = default_rules() if kept is None else _rules_of(kept, exp.path)
    # Its own functions bound by name (nothing imported until a program is evaluated),
    # from the config its store keeps; one written before the key existed is not parsed
    # (an old experiment reads as it always did).
    started = exp.store.meta("config")
    if started is None or "grammar_functions" not in started:
        return rules
    bindings = config_from_text(started).grammar_functions
    return bind_functions(rules, bound_functions(bindings)) if bindings else rules


def _rules_of(kept: GrammarCopy, directory: Path) -> RuleSet:
    return rules_from_text(kept.text, kept.name, f"{kept.name} (kept in {directory})")
