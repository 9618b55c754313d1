"""Deriving random trees from a grammar (G or G*) within size and depth limits.

A tree is grown as its leftmost derivation: for the leftmost nonterminal the
grammar is asked ``choose(lhs, context, expression, rng, allowed)``, where
``context`` is the tuple of rule ids applied before and ``allowed`` the
alternatives that still fit the budget (``None`` when all do):

* size: the tree's smallest possible completion must stay within ``max_size``
  (every pending nonterminal reserves the fewest symbols it can still yield);
* depth: an alternative is allowed only if its shallowest completion stays
  within the depth cap; in ``full`` mode, statements above the cap's level
  choose only alternatives that lead to another statement, as long as the size
  budget lets them and the grammar gives them a positive probability there
  (``Grammar.mass``): under G* full growth never forces a rule the learned
  table gives probability 0.

Rules with a single alternative are applied without asking the grammar. The
integer k of rule 8 is drawn uniformly by :func:`derive`.
"""

from __future__ import annotations

import numpy as np

from snakebot.config import TreeLimits
from snakebot.gp.genotype import Genotype
from snakebot.gp.tree import Node
from snakebot.grammar.cfg import EXPRESSIONS, Alternative, Grammar

GROW = "grow"
FULL = "full"
METHODS = (GROW, FULL)


class _Deriver:
    def __init__(
        self,
        grammar: Grammar,
        expression: str,
        rng: np.random.Generator,
        trace: list[str],
        slack: int,
        cap: int,
        method: str,
    ) -> None:
        self.grammar = grammar
        self.rules = grammar.rules
        self.expression = expression
        self.rng = rng
        self.trace = trace
        self.slack = slack
        self.cap = cap
        self.full = method == FULL

    def _mass(self, lhs: str, context: tuple[str, ...], subset: tuple[Alternative, ...]) -> float:
        mass = getattr(self.grammar, "mass", None)
        return 1.0 if mass is None else mass(lhs, context, self.expression, subset)

    def expand(self, lhs: str, above: int) -> Node:
        rules = self.rules
        expression = self.expression
        alts = rules.alternatives(lhs, expression)
        is_statement = lhs == rules.statement
        here = above + 1 if is_statement else above
        if len(alts) == 1:
            alt = alts[0]
        else:
            base = rules.min_size(lhs, expression)
            allowed = [
                a
                for a in alts
                if rules.alt_min_size(a, expression) - base <= self.slack
                and here + rules.alt_min_depth(a, expression) <= self.cap
            ]
            if not allowed:  # cannot happen for a consistent budget; stay safe
                allowed = [min(alts, key=lambda a: rules.alt_min_size(a, expression))]
            context = tuple(self.trace)
            if self.full and is_statement and here < self.cap:
                deeper = tuple(a for a in allowed if rules.is_recursive(a, expression))
                if deeper and self._mass(lhs, context, deeper) > 0:
                    allowed = list(deeper)
            subset: tuple[Alternative, ...] | None = (
                None if len(allowed) == len(alts) else tuple(allowed)
            )
            alt = self.grammar.choose(lhs, context, expression, self.rng, subset)
            self.slack -= rules.alt_min_size(alt, expression) - base
        self.trace.append(alt.rule_id)
        k: int | None = None
        span = rules.int_range(alt)
        if span is not None:
            k = int(self.rng.integers(span[0], span[1] + 1))
        kids = tuple(self.expand(x, here) for x in rules.nonterminal_children(alt))
        return Node(alt, kids, k)


def derive(
    grammar: Grammar,
    expression: str,
    rng: np.random.Generator,
    lhs: str | None = None,
    *,
    context: tuple[str, ...] = (),
    statements_above: int = 0,
    max_depth: int,
    max_size: int,
    method: str = GROW,
) -> Node:
    """Derive a random tree from ``lhs`` (default: the start symbol).

    ``context`` is the derivation prefix before this tree (the rule ids applied
    before it in the whole expression), ``statements_above`` the number of
    ``STM`` nodes above it; ``max_depth`` caps the depth counted from the root of
    the whole expression, ``max_size`` the size of the new tree. ``method``
    ``"grow"`` stops anywhere within the caps; ``"full"`` keeps growing until the
    depth cap (or the size budget) stops it.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    rules = grammar.rules
    lhs = lhs if lhs is not None else rules.start
    least_size = rules.min_size(lhs, expression)
    least_depth = statements_above + rules.min_depth(lhs, expression)
    if max_size < least_size or max_depth < least_depth:
        raise ValueError(
            f"no {lhs} tree fits size {max_size} and depth {max_depth} "
            f"(it needs at least size {least_size} and depth {least_depth})"
        )
    deriver = _Deriver(
        grammar, expression, rng, list(context), max_size - least_size, max_depth, method
    )
    return deriver.expand(lhs, statements_above)


def random_tree(
    grammar: Grammar,
    expression: str,
    rng: np.random.Generator,
    limits: TreeLimits,
    depth: int,
    method: str,
) -> Node:
    """One expression tree of depth at most ``depth`` (exactly, for ``full``, size allowing)."""
    return derive(
        grammar,
        expression,
        rng,
        max_depth=min(depth, limits.max_depth),
        max_size=limits.max_size,
        method=method,
    )


def random_genotype(
    grammar: Grammar,
    rng: np.random.Generator,
    limits: TreeLimits | None = None,
    depth: int | None = None,
    method: str | None = None,
) -> Genotype:
    """A random genotype; both trees use one depth (default: uniform in the init
    range) and one method (default: grow or full with probability 1/2 each)."""
    limits = limits if limits is not None else TreeLimits()
    if depth is None:
        depth = int(rng.integers(limits.init_min_depth, limits.init_max_depth + 1))
    if method is None:
        method = METHODS[int(rng.integers(2))]
    h, v = (random_tree(grammar, e, rng, limits, depth, method) for e in EXPRESSIONS)
    return Genotype(h, v)


def ramped_population(
    grammar: Grammar,
    rng: np.random.Generator,
    n: int,
    limits: TreeLimits | None = None,
    unique: bool = True,
    max_retries: int = 20,
) -> list[Genotype]:
    """Ramped half-and-half: individual i has depth init_min_depth + (i // 2) mod
    (ramp length) and alternates grow (even i) and full (odd i).

    With ``unique``, an individual whose :meth:`Genotype.key` is already in the
    population is drawn again, up to ``max_retries`` times (then kept).
    """
    limits = limits if limits is not None else TreeLimits()
    ramp = list(range(limits.init_min_depth, limits.init_max_depth + 1))
    population: list[Genotype] = []
    seen: set[str] = set()
    for i in range(n):
        depth = ramp[(i // 2) % len(ramp)]
        method = GROW if i % 2 == 0 else FULL
        genotype = random_genotype(grammar, rng, limits, depth, method)
        tries = 0
        while unique and genotype.key() in seen and tries < max_retries:
            genotype = random_genotype(grammar, rng, limits, depth, method)
            tries += 1
        seen.add(genotype.key())
        population.append(genotype)
    return population


def grammar_population(
    grammar: Grammar,
    rng: np.random.Generator,
    n: int,
    limits: TreeLimits | None = None,
) -> list[Genotype]:
    """``n`` genotypes drawn from the grammar itself: every tree grown (``grow``) from
    the start symbol, each choice the grammar's (G*: its learned probabilities,
    stop-or-recurse included), restricted only by ``max_size`` and the depth cap
    ``init_max_depth``; no minimum depth is forced and duplicates are kept (they
    are measured once), so the population is an i.i.d. sample of the grammar within
    the limits (docs/gp.md, "Initial population")."""
    limits = limits if limits is not None else TreeLimits()
    return [
        Genotype(
            *(
                random_tree(grammar, e, rng, limits, limits.init_max_depth, GROW)
                for e in EXPRESSIONS
            )
        )
        for _ in range(n)
    ]
