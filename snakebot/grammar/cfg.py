"""The rules of the grammar (read from a BNF file) and the context-free grammar G.

A :class:`RuleSet` is the production rules P of Fig. 4 with the paper's ids; it
is shared by the context-free grammar G (:class:`ContextFreeGrammar`, uniform
choice) and by the learned grammar G* (:mod:`snakebot.grammar.learned`). GP code
asks a :class:`Grammar` only ``choose(lhs, context, expression, rng, allowed)``;
the rule set answers structural questions (which symbols are nonterminals, the
smallest tree an alternative can still yield, ...).
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from snakebot.errors import ConfigError
from snakebot.reading import LIMITS, read_text

HORIZONTAL = "horizontal"
VERTICAL = "vertical"
EXPRESSIONS: tuple[str, str] = (HORIZONTAL, VERTICAL)

#: The nonterminal whose nesting is the depth of an expression tree (docs/gp.md).
STATEMENT = "STM"

_RANGE = re.compile(r"^(\d+)\.\.(\d+)$")
_LINE = re.compile(r"^\((?P<ids>[0-9.\-]+)\)\s+(?P<lhs>\S+)\s+::=\s+(?P<rhs>.+)$")
_RULE_ID = re.compile(r"^\d+(\.\d+)*$")

#: The name of the packaged grammar of the paper (Fig. 4).
DEFAULT_NAME = "snakebot.bnf"


@dataclass(frozen=True)
class Alternative:
    """One right-hand side of a production rule, e.g. ``2.4: STM -> CONST_x10``."""

    rule_id: str  # the paper's id: "2.4", "7.3", "8"
    lhs: str  # "STM"
    rhs: tuple[str, ...]  # ("OP1", "STM") or a terminal ("sin",)
    # What a function symbol of one's own means (snakebot.gp.functions), bound by
    # RuleSet.with_functions; None for every symbol the phenotype knows itself.
    meaning: Any = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        return f"{self.rule_id}: {self.lhs} -> {' '.join(self.rhs)}"


def rule_sort_key(rule_id: str) -> tuple[int, ...]:
    """Order rule ids numerically: "2.10" after "2.9", "10" after "9.2"."""
    return tuple(int(part) for part in rule_id.split("."))


class RuleSet:
    """The production rules of a grammar and what can be derived from them.

    ``expression`` arguments are ``"horizontal"`` or ``"vertical"``; an
    alternative marked ``[vertical]`` in the BNF file (7.3, VAR -> ADF) exists in
    the vertical grammar only.
    """

    def __init__(
        self,
        rules: Sequence[tuple[Alternative, frozenset[str]]],
        statement: str = STATEMENT,
        source: str = "<rules>",
        *,
        lines: Sequence[int] | None = None,
        name: str | None = None,
        text: str | None = None,
    ) -> None:
        self.source = source
        #: The grammar's name (its file name): what a learned table records.
        self.name = name if name is not None else source
        #: The BNF text it was read from (None: built in code), what an experiment copies.
        self.text = text
        self._lines: dict[str, int] = {}
        if not rules:
            raise ConfigError(f"{source}: the grammar has no rules")
        self.start: str = rules[0][0].lhs
        self.statement = statement
        self.all_rules: tuple[Alternative, ...] = tuple(alt for alt, _ in rules)
        self._expressions: dict[str, frozenset[str]] = {}
        self._by_id: dict[str, Alternative] = {}
        lhs_order: list[str] = []
        for index, (alt, expressions) in enumerate(rules):
            line = lines[index] if lines is not None else None
            if alt.rule_id in self._by_id:
                first = self.where(alt.rule_id)
                here = f"{source}:{line}" if line is not None else source
                raise ConfigError(f"{here}: rule id {alt.rule_id} is used twice (also {first})")
            if line is not None:
                self._lines[alt.rule_id] = line
            self._by_id[alt.rule_id] = alt
            self._expressions[alt.rule_id] = expressions
            if alt.lhs not in lhs_order:
                lhs_order.append(alt.lhs)
        self.nonterminals: tuple[str, ...] = tuple(lhs_order)
        self._nonterminals = frozenset(lhs_order)
        if statement not in self._nonterminals:
            raise ConfigError(f"{source}: the grammar has no {statement} rule")
        self._alts: dict[tuple[str, str], tuple[Alternative, ...]] = {}
        for expression in EXPRESSIONS:
            for lhs in self.nonterminals:
                alts = tuple(
                    a
                    for a in self.all_rules
                    if a.lhs == lhs and expression in self._expressions[a.rule_id]
                )
                self._alts[(expression, lhs)] = alts
        self._ranges: dict[str, tuple[int, int]] = {}
        for alt in self.all_rules:
            for sym in alt.rhs:
                match = _RANGE.match(sym)
                if match and sym not in self._nonterminals:
                    where = self.where(alt.rule_id)
                    if len(alt.rhs) != 1:
                        raise ConfigError(f"{where}: rule {alt.rule_id}: a range must stand alone")
                    if max(len(match.group(1)), len(match.group(2))) > 9:  # before int()
                        raise ConfigError(
                            f"{where}: rule {alt.rule_id}: the range {sym[:40]} has a bound "
                            "beyond 999999999"
                        )
                    lo, hi = int(match.group(1)), int(match.group(2))
                    if lo > hi:
                        raise ConfigError(f"{where}: rule {alt.rule_id}: empty range {sym}")
                    self._ranges[alt.rule_id] = (lo, hi)
        self._check_reachable()
        self._analyse()
        self.digest = hashlib.sha256(self.canonical().encode("utf-8")).hexdigest()
        #: Symbols bound to functions of one's own (:meth:`with_functions`).
        self.functions: dict[str, Any] = {}

    def with_functions(self, functions: Mapping[str, Any]) -> RuleSet:
        """These rules with the terminal symbols of ``functions`` meaning them: a copy
        whose alternatives yielding such a symbol carry its function
        (:attr:`Alternative.meaning`). The digest is the rules', unchanged: a binding is
        recorded beside the grammar (:attr:`functions`), as an operator is."""
        used = {a.rhs[0] for a in self.all_rules if len(a.rhs) == 1}
        for symbol in functions:
            if symbol in self._nonterminals or symbol not in used:
                raise ConfigError(
                    f"grammar_functions.{symbol}: {self.source} has no terminal {symbol!r} "
                    "to bind (name it in a rule, e.g. OP1 ::= sin | cos | "
                    f"{symbol})"
                )
        bound = copy.copy(self)
        swap = {
            a.rule_id: dataclasses.replace(a, meaning=functions[a.rhs[0]])
            for a in self.all_rules
            if len(a.rhs) == 1 and a.rhs[0] in functions
        }
        bound.all_rules = tuple(swap.get(a.rule_id, a) for a in self.all_rules)
        bound._by_id = {a.rule_id: a for a in bound.all_rules}
        bound._alts = {k: tuple(swap.get(a.rule_id, a) for a in v) for k, v in self._alts.items()}
        bound.functions = {**self.functions, **functions}
        return bound

    def where(self, rule_id: str) -> str:
        """``file:line`` of a rule, for messages (the file alone if the line is unknown)."""
        line = self._lines.get(rule_id)
        return self.source if line is None else f"{self.source}:{line}"

    def canonical(self) -> str:
        """The rules without layout or comments, in id order: what :attr:`digest` hashes,
        so two files that differ only in comments and spacing are one grammar."""
        return "".join(
            f"({a.rule_id}) {a.lhs} ::= {' '.join(a.rhs)} "
            f"[{','.join(sorted(self._expressions[a.rule_id]))}]\n"
            for a in sorted(self.all_rules, key=lambda a: rule_sort_key(a.rule_id))
        )

    def _check_reachable(self) -> None:
        """Every rule must be reachable from the start symbol (an unreachable one is a
        typo: a nonterminal spelt one way on the left and another on the right)."""
        reached, todo = {self.start}, [self.start]
        while todo:
            lhs = todo.pop()
            for alt in self.all_rules:
                if alt.lhs == lhs:
                    for x in alt.rhs:
                        if x in self._nonterminals and x not in reached:
                            reached.add(x)
                            todo.append(x)
        for alt in self.all_rules:
            if alt.lhs not in reached:
                raise ConfigError(
                    f"{self.where(alt.rule_id)}: {alt.lhs} is not reachable from the start "
                    f"symbol {self.start} (no rule uses it on its right-hand side)"
                )

    # -- structure -----------------------------------------------------------------

    def _analyse(self) -> None:
        """Smallest size and depth each nonterminal and alternative can still yield."""
        inf = 10**9
        self._min_size: dict[tuple[str, str], int] = {}
        self._min_depth: dict[tuple[str, str], int] = {}
        self._alt_size: dict[tuple[str, str], int] = {}
        self._alt_depth: dict[tuple[str, str], int] = {}
        self._recursive: dict[tuple[str, str], bool] = {}
        for expression in EXPRESSIONS:
            size = dict.fromkeys(self.nonterminals, inf)
            depth = dict.fromkeys(self.nonterminals, inf)
            changed = True
            while changed:
                changed = False
                for lhs in self.nonterminals:
                    for alt in self._alts[(expression, lhs)]:
                        s = sum(size[x] if x in self._nonterminals else 1 for x in alt.rhs)
                        d = max((depth[x] for x in alt.rhs if x in self._nonterminals), default=0)
                        d += 1 if lhs == self.statement else 0
                        if s < size[lhs]:
                            size[lhs], changed = s, True
                        if d < depth[lhs]:
                            depth[lhs], changed = d, True
            for lhs in self.nonterminals:
                if size[lhs] >= inf:
                    first = next((a for a in self.all_rules if a.lhs == lhs), None)
                    where = self.where(first.rule_id) if first is not None else self.source
                    raise ConfigError(
                        f"{where}: {lhs} cannot derive a string of terminals "
                        f"in the {expression} grammar (every alternative recurses)"
                    )
                self._min_size[(expression, lhs)] = size[lhs]
                self._min_depth[(expression, lhs)] = depth[lhs]
            reach: dict[str, set[str]] = {
                lhs: {
                    x
                    for a in self._alts[(expression, lhs)]
                    for x in a.rhs
                    if x in self._nonterminals
                }
                for lhs in self.nonterminals
            }
            changed = True
            while changed:
                changed = False
                for lhs in self.nonterminals:
                    more = set().union(*(reach[x] for x in reach[lhs])) - reach[lhs]
                    if more:
                        reach[lhs] |= more
                        changed = True
            for lhs in self.nonterminals:
                for alt in self._alts[(expression, lhs)]:
                    key = (expression, alt.rule_id)
                    kids = [x for x in alt.rhs if x in self._nonterminals]
                    self._alt_size[key] = sum(
                        size[x] if x in self._nonterminals else 1 for x in alt.rhs
                    )
                    self._alt_depth[key] = max((depth[x] for x in kids), default=0)
                    self._recursive[key] = any(
                        x == self.statement or self.statement in reach[x] for x in kids
                    )

    def is_nonterminal(self, symbol: str) -> bool:
        """Whether ``symbol`` is a nonterminal (has rules) of this grammar."""
        return symbol in self._nonterminals

    def alternatives(self, lhs: str, expression: str) -> tuple[Alternative, ...]:
        """The alternatives of ``lhs`` in the grammar of ``expression``, in id order."""
        try:
            return self._alts[(expression, lhs)]
        except KeyError:
            if expression not in EXPRESSIONS:
                raise ValueError(
                    f"expression must be one of {EXPRESSIONS}, got {expression!r}"
                ) from None
            raise KeyError(f"{lhs!r} is not a nonterminal of the grammar") from None

    def choice_lhs(self, expression: str) -> tuple[str, ...]:
        """Nonterminals with more than one alternative (the rules G* learns)."""
        return tuple(
            lhs for lhs in self.nonterminals if len(self.alternatives(lhs, expression)) > 1
        )

    def rule(self, rule_id: str) -> Alternative:
        """The alternative with this id (``KeyError`` if there is none)."""
        return self._by_id[rule_id]

    def get(self, rule_id: str) -> Alternative | None:
        """The alternative with this id, or None."""
        return self._by_id.get(rule_id)

    def in_expression(self, alt: Alternative, expression: str) -> bool:
        """Whether ``alt`` belongs to the grammar of ``expression`` (horizontal or vertical)."""
        return expression in self._expressions.get(alt.rule_id, frozenset())

    def int_range(self, alt: Alternative) -> tuple[int, int] | None:
        """``(lo, hi)`` for an integer-range alternative such as rule 8, else ``None``."""
        return self._ranges.get(alt.rule_id)

    def nonterminal_children(self, alt: Alternative) -> tuple[str, ...]:
        """The nonterminals of ``alt``'s right-hand side, in order: the subtrees a node built
        with it has."""
        return tuple(x for x in alt.rhs if x in self._nonterminals)

    def min_size(self, lhs: str, expression: str) -> int:
        """Fewest terminal symbols a tree rooted at ``lhs`` can have."""
        return self._min_size[(expression, lhs)]

    def min_depth(self, lhs: str, expression: str) -> int:
        """Fewest statement levels a tree rooted at ``lhs`` can have (``STM`` counts 1)."""
        return self._min_depth[(expression, lhs)]

    def alt_min_size(self, alt: Alternative, expression: str) -> int:
        """Fewest terminal symbols a node built with ``alt`` can have."""
        return self._alt_size[(expression, alt.rule_id)]

    def alt_min_depth(self, alt: Alternative, expression: str) -> int:
        """Fewest statement levels below a node built with ``alt`` (its own STM excluded)."""
        return self._alt_depth[(expression, alt.rule_id)]

    def is_recursive(self, alt: Alternative, expression: str) -> bool:
        """Whether ``alt`` leads to another statement (it can make the tree deeper)."""
        return self._recursive[(expression, alt.rule_id)]

    def describe(self, lhs: str, expression: str) -> str:
        """Ids of the alternatives of ``lhs``, e.g. ``"2.1-2.5"``, for messages."""
        ids = [a.rule_id for a in self.alternatives(lhs, expression)]
        return ids[0] if len(ids) == 1 else f"{ids[0]}-{ids[-1]}"


def parse_bnf(text: str, source: str = "<bnf>", name: str | None = None) -> RuleSet:
    """Read a grammar in the format of ``snakebot.bnf`` (see the comments there); every
    error names ``source`` and the line."""
    rules: list[tuple[Alternative, frozenset[str]]] = []
    lines: list[int] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"{source}:{number}"
        match = _LINE.match(line)
        if not match:
            raise ConfigError(f"{where}: expected '(ids) LHS ::= alternative | ...', got {line!r}")
        lhs = match.group("lhs")
        options = [o.strip() for o in match.group("rhs").split("|")]
        if any(len(part) > 9 for part in re.split(r"[.\-]", match.group("ids"))):
            raise ConfigError(f"{where}: a rule id with a number beyond 999999999")
        ids = _expand_ids(match.group("ids"), len(options), where)
        for rule_id, option in zip(ids, options, strict=True):
            symbols = option.split()
            expressions = frozenset(EXPRESSIONS)
            if symbols and symbols[-1].startswith("[") and symbols[-1].endswith("]"):
                wanted = frozenset(s.strip() for s in symbols[-1][1:-1].split(","))
                unknown = wanted - frozenset(EXPRESSIONS)
                if unknown:
                    raise ConfigError(
                        f"{where}: unknown expression {sorted(unknown)}; use {list(EXPRESSIONS)}"
                    )
                expressions = wanted
                symbols = symbols[:-1]
            if not symbols:
                raise ConfigError(f"{where}: empty alternative {rule_id}")
            rules.append((Alternative(rule_id, lhs, tuple(symbols)), expressions))
            lines.append(number)
    return RuleSet(rules, source=source, lines=lines, name=name, text=text)


def _expand_ids(spec: str, count: int, where: str) -> list[str]:
    if "-" not in spec:
        if count != 1:
            raise ConfigError(f"{where}: rule ({spec}) has {count} alternatives but one id")
        if not _RULE_ID.match(spec):
            raise ConfigError(f"{where}: bad rule id ({spec}); write e.g. (3) or (2.1-2.5)")
        return [spec]
    first, last = spec.split("-", 1)
    head, _, lo = first.rpartition(".")
    head2, _, hi = last.rpartition(".")
    if (
        not head
        or head != head2
        or not _RULE_ID.match(head)
        or not lo.isdigit()
        or not hi.isdigit()
    ):
        raise ConfigError(f"{where}: bad rule ids ({spec}); write e.g. (2.1-2.5)")
    if max(len(lo), len(hi)) > 9:  # checked before int(): 5000 digits are an error, not a hang
        raise ConfigError(f"{where}: rule ids ({spec[:40]}) number beyond 999999999")
    if int(hi) - int(lo) + 1 != count:  # before the list: (2.1-2.999999999) is one line
        raise ConfigError(
            f"{where}: ids ({spec}) number {max(int(hi) - int(lo) + 1, 0)} but the rule has {count}"
        )
    ids = [f"{head}.{i}" for i in range(int(lo), int(hi) + 1)]
    if len(ids) != count:
        raise ConfigError(f"{where}: ids ({spec}) number {len(ids)} but the rule has {count}")
    return ids


#: The largest grammar file read (a grammar is a page of rules; /dev/zero is a path too).
MAX_BNF_BYTES = LIMITS["grammar"]


def read_bnf(path: str | Path) -> str:
    """The text of a BNF grammar file (a regular file of at most 1 MiB, UTF-8, a
    byte-order mark dropped), or a one-line ConfigError naming it."""
    return read_text(path, "grammar", ConfigError)


def load_rules(path: str | Path) -> RuleSet:
    """Read a BNF grammar file (its structure only: :func:`snakebot.gp.load_grammar_file`
    also checks that GP can build and evaluate its programs)."""
    path = Path(path)
    return parse_bnf(read_bnf(path), source=str(path), name=path.name)


@lru_cache(maxsize=1)
def default_rules() -> RuleSet:
    """The grammar G of the paper, read from the packaged ``snakebot.bnf``."""
    text = resources.files("snakebot.grammar").joinpath(DEFAULT_NAME).read_text("utf-8")
    return parse_bnf(text, source=DEFAULT_NAME, name=DEFAULT_NAME)


@lru_cache(maxsize=16)
def rules_from_text(text: str, name: str, source: str) -> RuleSet:
    """The rule set of a BNF text kept elsewhere (an experiment's store, a grammar.json),
    one object per text (the caches keyed by a rule set stay warm)."""
    return parse_bnf(text, source=source, name=name)


@runtime_checkable
class Grammar(Protocol):
    """What GP generation and mutation need from a grammar (G or G*)."""

    name: str
    rules: RuleSet
    fallbacks: dict[str, int]
    choices: int  # choices among two or more alternatives since the last reset

    def reset_counters(self) -> None:
        """Zero :attr:`choices` and :attr:`fallbacks` (the loop does, before each generation)."""

    def alternatives(self, lhs: str, expression: str) -> tuple[Alternative, ...]:
        """The alternatives of ``lhs`` in the grammar of ``expression`` (the rule set's)."""

    def choose(
        self,
        lhs: str,
        context: tuple[str, ...],
        expression: str,
        rng: np.random.Generator,
        allowed: tuple[Alternative, ...] | None = None,
    ) -> Alternative:
        """One alternative of ``lhs``; ``allowed`` (a non-empty subset of the
        alternatives) restricts the choice, e.g. to those that still fit the
        size and depth budget; a probabilistic grammar renormalises over it."""
        ...

    def mass(
        self,
        lhs: str,
        context: tuple[str, ...],
        expression: str,
        subset: tuple[Alternative, ...],
    ) -> float:
        """Probability the grammar gives ``subset`` in this context (a preference
        such as ``full`` growth is honoured only where it is positive)."""
        ...


@runtime_checkable
class LearningGrammar(Grammar, Protocol):
    """A grammar that learns during a run (G*+, or a researcher's own arm).

    After every generation is measured the evolution loop hands it the generation's
    individuals, fittest first, and keeps what :meth:`learn_generation` returns (JSON
    data) in the generation's record under :attr:`record_key`; a resumed run gets a
    fresh grammar and :meth:`replay_all` of those records, which must bring it to
    exactly the state it had. The next generation varies with the grammar as it is.
    """

    record_key: str
    updates: int  # generations learned from or replayed; 0 for a fresh grammar

    def learn_generation(self, ranked: Iterable[tuple[Any, float]]) -> dict[str, Any]:
        """Learn from one measured generation, ``(individual, fitness)`` pairs fittest first;
        the JSON data the record keeps (:meth:`replay_all` repeats the learning from it)."""

    def replay_all(self, updates: Iterable[Mapping[str, Any] | None]) -> None:
        """Bring a fresh grammar to the state the kept generations left it in, from their
        records (None: a generation that learned nothing)."""


class ContextFreeGrammar:
    """The grammar G: every alternative of a rule is equally likely, in any context."""

    name = "G"

    def __init__(self, rules: RuleSet | None = None) -> None:
        self.rules = rules if rules is not None else default_rules()
        self.fallbacks: dict[str, int] = {}
        self.choices = 0

    def alternatives(self, lhs: str, expression: str) -> tuple[Alternative, ...]:
        """The rule set's alternatives of ``lhs`` in ``expression``."""
        return self.rules.alternatives(lhs, expression)

    def choose(
        self,
        lhs: str,
        context: tuple[str, ...],
        expression: str,
        rng: np.random.Generator,
        allowed: tuple[Alternative, ...] | None = None,
    ) -> Alternative:
        """One of the alternatives (or of ``allowed``), uniformly; a single one is taken
        without a draw and is not counted as a choice."""
        alts = allowed if allowed is not None else self.rules.alternatives(lhs, expression)
        if not alts:
            raise ValueError(f"no alternative of {lhs} to choose from")
        if len(alts) == 1:
            return alts[0]
        self.choices += 1
        return alts[int(rng.integers(len(alts)))]

    def reset_counters(self) -> None:
        """Zero :attr:`choices` (G never falls back)."""
        self.choices = 0

    def mass(
        self,
        lhs: str,
        context: tuple[str, ...],
        expression: str,
        subset: tuple[Alternative, ...],
    ) -> float:
        """The share of ``lhs``'s alternatives that ``subset`` is (every one equally likely)."""
        return len(subset) / len(self.rules.alternatives(lhs, expression))

    def __repr__(self) -> str:
        return f"ContextFreeGrammar({self.rules.source})"


@lru_cache(maxsize=1)
def context_free_grammar() -> ContextFreeGrammar:
    """The grammar G of the paper (a shared instance: its counters mean nothing; count
    with :func:`counting`)."""
    return ContextFreeGrammar()


def counting(grammar: Grammar) -> Grammar:
    """A copy of ``grammar`` with its own counters at zero (its tables are shared, not
    copied): what one generation of one run chooses with, so that runs evolved side
    by side in threads never mix their counts."""
    copy_ = copy.copy(grammar)
    copy_.fallbacks = dict(grammar.fallbacks)
    copy_.reset_counters()
    return copy_


def usage(grammar: Grammar) -> dict[str, int]:
    """The counters of a grammar: ``choices`` (choices among two or more alternatives)
    and, for G*, how many of them fell back (``unseen_context``, ``zero_mass``,
    ``uniform``; docs/gp.md)."""
    return {"choices": grammar.choices, **grammar.fallbacks}
