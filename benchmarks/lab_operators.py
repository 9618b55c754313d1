"""A researcher's operator, as docs/extending.md's operator study uses it: a point
mutation that changes one constant and nothing else.

Named in a config as ``lab_operators:constant_point`` with this folder on the path
(``benchmarks/operator_study.py`` puts it there).
"""

from __future__ import annotations

from snakebot.grammar.cfg import EXPRESSIONS


def constant_point(genotype, grammar, rng, limits, /):
    """One constant of either expression drawn again: an integer-range constant (rule 8,
    k/10) gets another k of its range, a listed constant (rule 9: 3.1416, 1.5708)
    another alternative of its rule. A genotype without constants comes back as a
    copy, with no mutation point. Every draw is from ``rng``; the tree's shape, so
    its size and depth, never changes."""
    rules = grammar.rules
    constants = []
    for expression in EXPRESSIONS:
        for index, node in enumerate(genotype.tree(expression).preorder()):
            if node.children:
                continue
            others = [a for a in rules.alternatives(node.alt.lhs, expression) if a != node.alt]
            span = rules.int_range(node.alt)
            if span is not None and span[1] > span[0]:
                constants.append((expression, index, node, None, span))
            elif others and all(not rules.nonterminal_children(a) for a in others):
                if len(node.alt.rhs) == 1 and _is_number(node.alt.rhs[0]):
                    constants.append((expression, index, node, others, None))
    if not constants:
        return genotype.copy(), None
    expression, index, node, others, span = constants[int(rng.integers(len(constants)))]
    if span is not None:
        lo, hi = span
        k = int(rng.integers(lo, hi))  # hi - lo values besides the current one
        new = type(node)(node.alt, (), k if k < node.k else k + 1)
    else:
        new = type(node)(others[int(rng.integers(len(others)))])
    tree = genotype.tree(expression).replaced(index, new)
    return genotype.replace(expression, tree), (expression, index)


def _is_number(symbol: str) -> bool:
    try:
        float(symbol)
    except ValueError:
        return False
    return True
