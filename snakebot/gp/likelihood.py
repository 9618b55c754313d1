"""How much more likely one grammar makes a tree's rule choices than another.

A tree carries the rule of every node, so its leftmost derivation is known, and
with it the context of every choice (the rule ids applied before it). For the
choices of a subtree (the whole tree, or the subtree a mutation derived) this
gives, per choice among two or more alternatives, ``log P_p(rule | context) -
log P_q(rule | context)``: each probability is :meth:`Grammar.mass` of the
chosen alternative, the grammar's unrestricted distribution in that context
(G: uniform; G*: the learned one, else its fallbacks). Which alternatives the
size and depth budget still allowed at the time is not in the tree, so the
restriction is not taken into account. A choice ``p`` forbids (probability 0)
gives ``-inf``; one both grammars give the same probability, 0.
"""

from __future__ import annotations

import math

from snakebot.gp.tree import Node
from snakebot.grammar.cfg import Grammar


def choice_log_ratios(
    tree: Node, expression: str, p: Grammar, q: Grammar, first: int = 0
) -> list[float]:
    """``log P_p - log P_q`` of every choice in the subtree rooted at preorder node
    ``first`` of ``tree`` (0: the whole tree), in derivation order."""
    nodes = tree.nodes()
    prefix = [n.alt.rule_id for n in nodes]
    count = len(nodes[first].nodes())
    out: list[float] = []
    rules = p.rules
    for j in range(first, first + count):
        alt = nodes[j].alt
        if len(rules.alternatives(alt.lhs, expression)) < 2:
            continue
        context = tuple(prefix[:j])
        mp = p.mass(alt.lhs, context, expression, (alt,))
        mq = q.mass(alt.lhs, context, expression, (alt,))
        out.append(0.0 if mp == mq else _log(mp) - _log(mq))
    return out


def _log(x: float) -> float:
    return math.log(x) if x > 0 else -math.inf
