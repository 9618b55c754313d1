"""Typed crossover and typed subtree mutation (paper Section 2.2).

Both operators pick one of the two expressions (horizontal or vertical, each
with probability 1/2) and leave the other as a copy. Offspring share no node
with their parents, and their trees stay within the :class:`TreeLimits`
(provided the parents' trees do).
"""

from __future__ import annotations

import numpy as np

from snakebot.config import TreeLimits
from snakebot.gp.generate import GROW, derive
from snakebot.gp.genotype import Genotype
from snakebot.grammar.cfg import EXPRESSIONS, Grammar


def crossover(
    a: Genotype,
    b: Genotype,
    rng: np.random.Generator,
    limits: TreeLimits | None = None,
    max_tries: int = 10,
) -> tuple[Genotype, Genotype]:
    """Swap two subtrees whose roots carry the same tag, within one expression.

    The expression (horizontal with horizontal, or vertical with vertical) is
    chosen with probability 1/2. A crossover point of ``a`` is drawn uniformly
    among its non-root nodes whose tag occurs in ``b``'s tree, the point of ``b``
    uniformly among the nodes with that tag. If an offspring would break the
    limits, new points are drawn, ``max_tries`` times in all; then copies of the
    parents are returned.
    """
    limits = limits if limits is not None else TreeLimits()
    expression = EXPRESSIONS[int(rng.integers(2))]
    ta, tb = a.tree(expression), b.tree(expression)
    nodes_a, nodes_b = ta.nodes(), tb.nodes()
    by_tag: dict[str, list[int]] = {}
    for j in range(1, len(nodes_b)):
        by_tag.setdefault(nodes_b[j].alt.lhs, []).append(j)
    points = [i for i in range(1, len(nodes_a)) if nodes_a[i].alt.lhs in by_tag]
    if points:
        for _ in range(max_tries):
            i = points[int(rng.integers(len(points)))]
            sub_a = nodes_a[i]
            choices = by_tag[sub_a.alt.lhs]
            j = choices[int(rng.integers(len(choices)))]
            sub_b = nodes_b[j]
            if ta.size - sub_a.size + sub_b.size > limits.max_size:
                continue
            if tb.size - sub_b.size + sub_a.size > limits.max_size:
                continue
            child_a = ta.replaced(i, sub_b.copy())
            child_b = tb.replaced(j, sub_a.copy())
            if child_a.depth > limits.max_depth or child_b.depth > limits.max_depth:
                continue
            other = EXPRESSIONS[1 - EXPRESSIONS.index(expression)]
            return (
                a.replace(other, a.tree(other).copy()).replace(expression, child_a),
                b.replace(other, b.tree(other).copy()).replace(expression, child_b),
            )
    return a.copy(), b.copy()


def mutate(
    genotype: Genotype,
    grammar: Grammar,
    rng: np.random.Generator,
    limits: TreeLimits | None = None,
) -> Genotype:
    """:func:`mutate_at` without the point."""
    return mutate_at(genotype, grammar, rng, limits)[0]


def mutate_at(
    genotype: Genotype,
    grammar: Grammar,
    rng: np.random.Generator,
    limits: TreeLimits | None = None,
) -> tuple[Genotype, tuple[str, int]]:
    """Replace a random subtree by a new one derived from its tag with ``grammar``.

    The expression is chosen with probability 1/2, the node uniformly among the
    tree's non-root nodes. The new subtree is grown (``grow``) within the size
    and depth left by the rest of the tree; its derivation continues the
    derivation prefix of the tree up to that node, which is the context the
    grammar sees.

    Returns the offspring and the mutation point ``(expression, i)``: the new
    subtree is the one rooted at node ``i`` (preorder) of that expression's tree.
    """
    limits = limits if limits is not None else TreeLimits()
    expression = EXPRESSIONS[int(rng.integers(2))]
    tree = genotype.tree(expression)
    nodes = tree.nodes()
    i = int(rng.integers(1, len(nodes)))
    node = nodes[i]
    above = tree.statements_above()[i]
    rules = grammar.rules
    size = max(limits.max_size - (tree.size - node.size), rules.min_size(node.tag, expression))
    depth = max(limits.max_depth, above + rules.min_depth(node.tag, expression))
    prefix = tuple(n.alt.rule_id for n in nodes[:i])
    subtree = derive(
        grammar,
        expression,
        rng,
        node.tag,
        context=prefix,
        statements_above=above,
        max_depth=depth,
        max_size=size,
        method=GROW,
    )
    new_tree = tree.replaced(i, subtree)
    other = EXPRESSIONS[1 - EXPRESSIONS.index(expression)]
    child = genotype.replace(other, genotype.tree(other).copy()).replace(expression, new_tree)
    return child, (expression, i)
