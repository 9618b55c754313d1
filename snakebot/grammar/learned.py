"""The learned probabilistic context-sensitive grammar G* (paper Section 3.2, Fig. 7).

Each best-of-run program is read as its leftmost derivation. Every application
of a rule with alternatives (2 STM, 4 OP1, 6 OP2, 7 VAR, 9 CONST_PI) adds a
reward to the entry (expression, context, LHS, RHS) of the probability
distribution table, where the context is the K rule ids applied just before it
(padded with ``^`` at the start of a derivation). The reward is 1 (``count``) or
the program's fitness (``fitness``). A context's probability distribution is

    PD(rhs) = (ARV(rhs) + A) / sum over the LHS's alternatives of (ARV + A)

with the pseudo-count A (``smoothing``, 0 in the paper). ``choose`` (the
paper's GetProduction) draws in proportion to PD. A context that no program
reached falls back to the context-free learned distribution (all contexts of
that LHS added up), then to uniform; every fallback is counted in
:attr:`LearnedGrammar.fallbacks`. Rule 8's constant stays uniform.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from snakebot.errors import ConfigError
from snakebot.grammar.cfg import EXPRESSIONS, Alternative, RuleSet, default_rules, rule_sort_key

FORMAT = "snakegp-learned-grammar"
VERSION = 1
START = "^"  #: pads the context at the start of a derivation
REWARDS = ("count", "fitness")
MAX_CONTEXT_DEPTH = 8
#: Bounds that keep every sum of the table finite (reward values add up in fsum).
MAX_SMOOTHING = 1e6
MAX_REWARD_VALUE = 1e15
FALLBACKS = ("unseen_context", "zero_mass", "uniform")

Key = tuple[str, tuple[str, ...], str]  # (expression, context, lhs)


class Program(Protocol):
    """What G* needs of a program: its text and its leftmost derivations (a Genotype)."""

    def sexprs(self) -> tuple[str, str]:
        """The (horizontal, vertical) S-expressions."""

    def derivation(self, expression: str) -> list[str]:
        """The rule ids of one expression's leftmost derivation."""


@dataclass(frozen=True)
class SourceProgram:
    """A best-of-run program the grammar is learned from.

    ``derivations`` (rule ids of each expression's leftmost derivation) are what
    learning reads; a grammar read back from grammar.json keeps only the text.
    """

    horizontal: str  # S-expressions
    vertical: str
    fitness: float
    run: int | None = None
    file: str | None = None
    derivations: dict[str, tuple[str, ...]] = field(default_factory=dict, compare=False)

    @classmethod
    def of(
        cls, program: Program, fitness: float, run: int | None = None, file: str | None = None
    ) -> SourceProgram:
        """A program's texts and derivations, with its fitness and where it came from."""
        horizontal, vertical = program.sexprs()
        derivations = {e: tuple(program.derivation(e)) for e in EXPRESSIONS}
        return cls(horizontal, vertical, float(fitness), run, file, derivations)


@dataclass(frozen=True)
class Entry:
    """One row of the probability distribution table (Fig. 7)."""

    expression: str
    context: tuple[str, ...]
    lhs: str
    rule_id: str
    rhs: tuple[str, ...]
    arv: float
    pd: float


def context_key(context: Sequence[str], depth: int) -> tuple[str, ...]:
    """The last ``depth`` rule ids of ``context``, padded with ``^`` at the front."""
    if depth == 0:
        return ()
    tail = tuple(context[-depth:])
    if len(tail) < depth:
        tail = (START,) * (depth - len(tail)) + tail
    return tail


def _context_sort(context: tuple[str, ...]) -> tuple[tuple[int, ...], ...]:
    return tuple((0,) if c == START else (1, *rule_sort_key(c)) for c in context)


def check_options(context_depth: Any, reward: Any, smoothing: Any) -> None:
    """Raise :class:`ConfigError` for a bad context depth, reward or smoothing."""
    if (
        isinstance(context_depth, bool)
        or not isinstance(context_depth, int)
        or not 0 <= context_depth <= MAX_CONTEXT_DEPTH
    ):
        raise ConfigError(
            f"context depth must be an integer in 0..{MAX_CONTEXT_DEPTH}, got {context_depth!r}"
        )
    if reward not in REWARDS:
        raise ConfigError(f"reward must be one of {', '.join(REWARDS)}, got {reward!r}")
    if (
        isinstance(smoothing, bool)
        or not isinstance(smoothing, int | float)
        or not math.isfinite(smoothing)
        or not 0 <= smoothing <= MAX_SMOOTHING
    ):
        raise ConfigError(
            f"smoothing must be a number in [0, {MAX_SMOOTHING:g}], got {smoothing!r}"
        )


class LearnedGrammar:
    """G*: choice in proportion to the probabilities learned for each context."""

    name = "G*"

    def __init__(
        self,
        arv: Mapping[Key, Mapping[str, float]],
        *,
        context_depth: int = 1,
        reward: str = "count",
        smoothing: float = 0.0,
        rules: RuleSet | None = None,
        source: str | None = None,
        programs: Sequence[SourceProgram] = (),
    ) -> None:
        check_options(context_depth, reward, smoothing)
        self.rules = rules if rules is not None else default_rules()
        self.context_depth = context_depth
        self.reward = reward
        self.smoothing = float(smoothing)
        self.source = source
        self.programs = tuple(programs)
        self._arv: dict[Key, dict[str, float]] = {}
        totals: dict[tuple[str, str], dict[str, float]] = {}
        for (expression, context, lhs), values in arv.items():
            if expression not in EXPRESSIONS:
                raise ConfigError(f"unknown expression {expression!r} in the grammar table")
            if not self.rules.is_nonterminal(lhs):
                raise ConfigError(f"unknown nonterminal {lhs!r} in the grammar table")
            if len(context) != context_depth:
                raise ConfigError(
                    f"context {list(context)} has {len(context)} rule ids, expected {context_depth}"
                )
            alts = self.rules.alternatives(lhs, expression)
            known = {a.rule_id for a in alts}
            for rule_id, value in values.items():
                if rule_id not in known:
                    raise ConfigError(
                        f"rule {rule_id!r} is not an alternative of {lhs} in the {expression} "
                        "grammar"
                    )
                if not (math.isfinite(value) and 0 <= value <= MAX_REWARD_VALUE):
                    raise ConfigError(
                        f"reward values must be in [0, {MAX_REWARD_VALUE:g}], got {value!r}"
                    )
            row = {a.rule_id: float(values.get(a.rule_id, 0.0)) for a in alts}
            self._arv[(expression, tuple(context), lhs)] = row
            total = totals.setdefault((expression, lhs), {a.rule_id: 0.0 for a in alts})
            for rule_id, value in row.items():
                total[rule_id] += value
        self._weights = {key: self._smoothed(row) for key, row in self._arv.items()}
        self._context_free = {key: self._smoothed(row) for key, row in totals.items()}
        self.fallbacks: dict[str, int] = dict.fromkeys(FALLBACKS, 0)
        self.choices = 0

    def _smoothed(self, row: Mapping[str, float]) -> dict[str, float]:
        return {rule_id: value + self.smoothing for rule_id, value in row.items()}

    # -- learning ------------------------------------------------------------------

    @classmethod
    def learn(
        cls,
        programs: Iterable[SourceProgram | tuple[Program, float]],
        *,
        context_depth: int = 1,
        reward: str = "count",
        smoothing: float = 0.0,
        rules: RuleSet | None = None,
        source: str | None = None,
    ) -> LearnedGrammar:
        """Learn the table from best-of-run programs, or ``(genotype, fitness)`` pairs."""
        check_options(context_depth, reward, smoothing)
        rules = rules if rules is not None else default_rules()
        sources = [
            p if isinstance(p, SourceProgram) else SourceProgram.of(p[0], p[1]) for p in programs
        ]
        if not sources:
            raise ConfigError("no programs to learn the grammar from")
        arv: dict[Key, dict[str, float]] = {}
        for index, program in enumerate(sources):
            fitness = program.fitness
            if reward == "fitness" and not (math.isfinite(fitness) and fitness >= 0):
                raise ConfigError(
                    f"program {index} has fitness {fitness!r}; the fitness reward needs "
                    "finite fitness values >= 0"
                )
            value = 1.0 if reward == "count" else float(fitness)
            for expression in EXPRESSIONS:
                choice = set(rules.choice_lhs(expression))
                derivation = list(program.derivations.get(expression, ()))
                if not derivation:
                    raise ConfigError(f"program {index} has no derivation to learn from")
                for i, rule_id in enumerate(derivation):
                    lhs = rules.rule(rule_id).lhs
                    if lhs not in choice:
                        continue
                    key = (expression, context_key(derivation[:i], context_depth), lhs)
                    row = arv.setdefault(key, {})
                    row[rule_id] = row.get(rule_id, 0.0) + value
        return cls(
            arv,
            context_depth=context_depth,
            reward=reward,
            smoothing=smoothing,
            rules=rules,
            source=source,
            programs=sources,
        )

    # -- the table -----------------------------------------------------------------

    def impossible(self) -> tuple[int, int]:
        """(alternatives of a learned context that G* can never choose there, all the
        alternatives of learned contexts): a probability of 0 comes from learning with
        ``smoothing`` 0 from programs that never used that alternative there."""
        weights = [w for row in self._weights.values() for w in row.values()]
        return sum(w == 0 for w in weights), len(weights)

    def table(self) -> dict[Key, dict[str, float]]:
        """The aggregated reward values of every learned context, in the order they were
        learned: what the constructor takes to make this grammar again."""
        return {key: dict(row) for key, row in self._arv.items()}

    def keys(self) -> list[Key]:
        """The learned contexts, in table order (expression, context, LHS)."""
        return sorted(self._arv, key=table_order(self.rules))

    def arv(self, expression: str, context: tuple[str, ...], lhs: str) -> dict[str, float] | None:
        """Aggregated reward values of a learned context (``None`` if not learned)."""
        row = self._arv.get((expression, tuple(context), lhs))
        return dict(row) if row is not None else None

    def distribution(
        self, expression: str, context: tuple[str, ...], lhs: str
    ) -> dict[str, float] | None:
        """PD of a learned context keyed by rule id (``None`` if not learned, or all zero)."""
        return _normalised(self._weights.get((expression, tuple(context), lhs)))

    def context_free_distribution(self, expression: str, lhs: str) -> dict[str, float] | None:
        """PD of ``lhs`` with all contexts added up (the first fallback)."""
        return _normalised(self._context_free.get((expression, lhs)))

    def effective_distribution(
        self, expression: str, context: Sequence[str], lhs: str
    ) -> tuple[dict[str, float], str]:
        """The distribution :meth:`choose` uses for a derivation prefix (no restriction),
        and which level it comes from: ``"context"``, ``"context_free"`` or ``"uniform"``."""
        found = self.distribution(expression, context_key(context, self.context_depth), lhs)
        if found is not None:
            return found, "context"
        found = self.context_free_distribution(expression, lhs)
        if found is not None:
            return found, "context_free"
        alts = self.rules.alternatives(lhs, expression)
        return {a.rule_id: 1.0 / len(alts) for a in alts}, "uniform"

    def entries(self) -> list[Entry]:
        """Every alternative of every learned context, zeros included, in table order."""
        out: list[Entry] = []
        for key in self.keys():
            expression, context, lhs = key
            row = self._arv[key]
            pd = _normalised(self._weights[key]) or dict.fromkeys(row, 0.0)
            for alt in self.rules.alternatives(lhs, expression):
                out.append(
                    Entry(
                        expression,
                        context,
                        lhs,
                        alt.rule_id,
                        alt.rhs,
                        row[alt.rule_id],
                        pd[alt.rule_id],
                    )
                )
        return out

    # -- choosing ------------------------------------------------------------------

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
        """GetProduction: an alternative of ``lhs`` drawn in proportion to its PD in
        the context (the last K rule ids of ``context``), renormalised over ``allowed``.

        Fallbacks, each counted in :attr:`fallbacks`: a context never learned
        (``unseen_context``) or whose allowed alternatives all have probability 0
        (``zero_mass``) uses the context-free learned distribution; if that too
        gives the allowed alternatives no mass, the choice is uniform over them
        (``uniform``).
        """
        alts = allowed if allowed is not None else self.rules.alternatives(lhs, expression)
        if not alts:
            raise ValueError(f"no alternative of {lhs} to choose from")
        if len(alts) == 1:
            return alts[0]
        self.choices += 1
        weights = self._weights.get((expression, context_key(context, self.context_depth), lhs))
        if weights is None:
            self.fallbacks["unseen_context"] += 1
        else:
            picked = _pick(weights, alts, rng)
            if picked is not None:
                return picked
            self.fallbacks["zero_mass"] += 1
        if self.context_depth > 0 or weights is None:
            picked = _pick(self._context_free.get((expression, lhs)), alts, rng)
            if picked is not None:
                return picked
        self.fallbacks["uniform"] += 1
        return alts[int(rng.integers(len(alts)))]

    def mass(
        self,
        lhs: str,
        context: tuple[str, ...],
        expression: str,
        subset: tuple[Alternative, ...],
    ) -> float:
        """Probability of ``subset`` in the distribution :meth:`choose` would use first
        (the context's, else the context-free one, else uniform)."""
        distribution, _level = self.effective_distribution(expression, context, lhs)
        return math.fsum(distribution.get(a.rule_id, 0.0) for a in subset)

    def get_production(
        self, context: tuple[str, ...], lhs: str, expression: str, rng: np.random.Generator
    ) -> tuple[str, ...]:
        """The paper's GetProduction(C, LHS) -> RHS."""
        return self.choose(lhs, context, expression, rng).rhs

    def most_biased(self, n: int | None = None) -> list[tuple[Key, float]]:
        """Learned contexts by decreasing total variation distance of their PD from
        uniform (ties in table order); the first ``n`` of them."""
        ranked = []
        for key in self.keys():
            pd = self.distribution(*key)
            ranked.append((key, distance_from_uniform(pd) if pd is not None else 0.0))
        ranked.sort(key=lambda item: -item[1])  # stable: ties keep table order
        return ranked if n is None else ranked[:n]

    def reset_counters(self) -> None:
        """Zero :attr:`choices` and every count of :attr:`fallbacks`."""
        self.fallbacks = dict.fromkeys(FALLBACKS, 0)
        self.choices = 0

    def __repr__(self) -> str:
        return (
            f"LearnedGrammar(context_depth={self.context_depth}, reward={self.reward!r}, "
            f"smoothing={self.smoothing}, contexts={len(self._arv)})"
        )


def _normalised(weights: Mapping[str, float] | None) -> dict[str, float] | None:
    if weights is None:
        return None
    total = sum(weights.values())
    if total <= 0:
        return None
    return {rule_id: w / total for rule_id, w in weights.items()}


def _pick(
    weights: Mapping[str, float] | None, alts: Sequence[Alternative], rng: np.random.Generator
) -> Alternative | None:
    """Draw from ``alts`` in proportion to ``weights`` (``None`` if they have no mass)."""
    if weights is None:
        return None
    w = [weights.get(a.rule_id, 0.0) for a in alts]
    total = math.fsum(w)
    if total <= 0:
        return None
    u = rng.random() * total
    last = None
    cumulative = 0.0
    for alt, weight in zip(alts, w, strict=True):
        if weight <= 0:
            continue
        cumulative += weight
        last = alt
        if u < cumulative:
            return alt
    return last


def _number(value: float) -> int | float:
    return int(value) if float(value).is_integer() and abs(value) < 2**53 else value


def total_variation(p: Mapping[str, float], q: Mapping[str, float]) -> float:
    """Total variation distance 1/2 sum |p - q| over the union of the keys."""
    keys = set(p) | set(q)
    return 0.5 * math.fsum(abs(p.get(k, 0.0) - q.get(k, 0.0)) for k in keys)


def distance_from_uniform(distribution: Mapping[str, float]) -> float:
    """How far a distribution is from the uniform one over its keys (total variation,
    0 to 1): how much G* learned in a context."""
    n = len(distribution)
    return total_variation(distribution, dict.fromkeys(distribution, 1.0 / n)) if n else 0.0


def table_order(rules: RuleSet) -> Any:
    """The sort key of table entries ``(expression, context, lhs)``: horizontal first,
    contexts in order, nonterminals in the rule set's order."""
    order = {lhs: i for i, lhs in enumerate(rules.nonterminals)}
    return lambda k: (EXPRESSIONS.index(k[0]), _context_sort(k[1]), order[k[2]])
