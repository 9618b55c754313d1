"""DOM-like derivation trees.

Every :class:`Node` is one application of a production rule: it carries the
alternative that created it (hence its nonterminal tag and rule id), one child
per nonterminal of that alternative's right-hand side, and for rule 8
(``CONST_x10 -> 0..20``) the integer ``k``. Terminal symbols are not nodes: they
are implied by the rule. The preorder of the nodes is the leftmost derivation.

Nodes are immutable by convention: operators build new trees and never share a
node between parent and offspring.

``size`` is the number of terminal symbols of the tree (= the number of symbols
of its prefix S-expression: functions plus variables and constants); ``depth``
is the number of ``STM`` nodes on the longest root-to-leaf path (= the depth of
the S-expression tree, a lone terminal having depth 1).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

from snakebot.errors import GenotypeError
from snakebot.grammar.cfg import HORIZONTAL, STATEMENT, Alternative, RuleSet, default_rules

#: One step of a derivation: the rule id and, for an integer-range rule (8), k.
Step = tuple[str, int | None]

#: The value of rule 8's integer k is k / INT_SCALE (the "x10" of CONST_x10).
INT_SCALE = 10


class Node:
    """One rule application in a derivation tree."""

    __slots__ = ("alt", "children", "k", "size", "depth")

    alt: Alternative
    children: tuple[Node, ...]
    k: int | None
    size: int
    depth: int

    def __init__(
        self, alt: Alternative, children: tuple[Node, ...] = (), k: int | None = None
    ) -> None:
        self.alt = alt
        self.children = children
        self.k = k
        size = len(alt.rhs) - len(children)
        depth = 0
        for child in children:
            size += child.size
            if child.depth > depth:
                depth = child.depth
        self.size = size
        self.depth = depth + 1 if alt.lhs == STATEMENT else depth

    @property
    def tag(self) -> str:
        """The nonterminal this node derives (``"STM"``, ``"OP1"``, ...)."""
        return self.alt.lhs

    @property
    def rule(self) -> str:
        """The id of the rule that created this node (``"2.1"``, ``"8"``, ...)."""
        return self.alt.rule_id

    # -- traversal -----------------------------------------------------------------

    def preorder(self) -> Iterator[Node]:
        """All nodes, in the order of the leftmost derivation."""
        stack = [self]
        while stack:
            node = stack.pop()
            yield node
            stack.extend(reversed(node.children))

    def nodes(self) -> list[Node]:
        """All nodes, in preorder (:meth:`preorder`), as a list."""
        return list(self.preorder())

    def derivation(self) -> list[str]:
        """The rule ids of the leftmost derivation (rule 8 appears as ``"8"``)."""
        return [n.alt.rule_id for n in self.preorder()]

    def steps(self) -> list[Step]:
        """The leftmost derivation with the constant of rule 8: ``[("1", None), ...]``."""
        return [(n.alt.rule_id, n.k) for n in self.preorder()]

    def statements_above(self) -> list[int]:
        """For each node in preorder, the number of ``STM`` nodes strictly above it."""
        out: list[int] = []
        stack: list[tuple[Node, int]] = [(self, 0)]
        while stack:
            node, above = stack.pop()
            out.append(above)
            below = above + (1 if node.alt.lhs == STATEMENT else 0)
            stack.extend((c, below) for c in reversed(node.children))
        return out

    # -- copying -------------------------------------------------------------------

    def copy(self) -> Node:
        """A deep copy: no node is shared with ``self``."""
        return Node(self.alt, tuple(c.copy() for c in self.children), self.k)

    def replaced(self, index: int, subtree: Node) -> Node:
        """A copy of this tree whose preorder node ``index`` is ``subtree``.

        Every other node is new; ``subtree`` is inserted as given (pass a fresh
        tree). The tags must match (typed replacement).
        """
        counter = [0]

        def walk(node: Node) -> Node:
            here = counter[0]
            counter[0] += 1
            if here == index:
                if subtree.alt.lhs != node.alt.lhs:
                    raise ValueError(f"cannot put a {subtree.tag} where a {node.tag} is")
                counter[0] += _count(node) - 1
                return subtree
            if here > index:
                return node.copy()
            return Node(node.alt, tuple(walk(c) for c in node.children), node.k)

        if not 0 <= index < _count(self):
            raise IndexError(f"node index {index} out of range")
        return walk(self)

    # -- comparison ----------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Node):
            return NotImplemented
        if self is other:
            return True
        if self.size != other.size or self.depth != other.depth:
            return False
        return self.steps() == other.steps()

    def __hash__(self) -> int:
        return hash(tuple(self.steps()))

    def __repr__(self) -> str:
        if self.alt.lhs == default_rules().start:
            return f"Node({to_sexpr(self)!r})"
        return f"Node({self.alt}, {len(self.children)} children)"

    # -- building from a derivation ------------------------------------------------

    @classmethod
    def from_derivation(
        cls,
        steps: Sequence[Step | str],
        expression: str = HORIZONTAL,
        rules: RuleSet | None = None,
        start: str | None = None,
    ) -> Node:
        """Rebuild a tree from its leftmost derivation (the inverse of :meth:`steps`).

        Items are ``(rule_id, k)`` pairs, or plain rule ids for rules other than
        an integer-range rule. Raises :class:`GenotypeError` if the sequence is
        not a complete leftmost derivation of ``start`` (default: the start
        symbol) in the grammar of ``expression``.
        """
        rules = rules if rules is not None else default_rules()
        items: list[Step] = [(s, None) if isinstance(s, str) else (s[0], s[1]) for s in steps]
        position = [0]

        def build(lhs: str) -> Node:
            i = position[0]
            if i >= len(items):
                raise GenotypeError(
                    f"derivation ends at step {i + 1} but {lhs} is still to be derived"
                )
            rule_id, k = items[i]
            position[0] += 1
            alt = rules.get(rule_id)
            if alt is None or alt.lhs != lhs or not rules.in_expression(alt, expression):
                raise GenotypeError(
                    f"derivation step {i + 1}: rule {rule_id!r} cannot rewrite {lhs} in the "
                    f"{expression} grammar (expected one of {rules.describe(lhs, expression)})"
                )
            span = rules.int_range(alt)
            if span is not None:
                if k is None or isinstance(k, bool) or not isinstance(k, int):
                    raise GenotypeError(f"derivation step {i + 1}: rule {rule_id} needs k")
                if not span[0] <= k <= span[1]:
                    raise GenotypeError(
                        f"derivation step {i + 1}: k={k} out of {span[0]}..{span[1]}"
                    )
            elif k is not None:
                raise GenotypeError(f"derivation step {i + 1}: rule {rule_id} takes no k")
            kids = tuple(build(x) for x in rules.nonterminal_children(alt))
            return cls(alt, kids, k)

        tree = build(start if start is not None else rules.start)
        if position[0] != len(items):
            raise GenotypeError(
                f"derivation has {len(items) - position[0]} steps after the tree is complete"
            )
        return tree


def _count(node: Node) -> int:
    n = 0
    stack = [node]
    while stack:
        x = stack.pop()
        n += 1
        stack.extend(x.children)
    return n


def check_derivable(tree: Node, expression: str, rules: RuleSet | None = None) -> None:
    """Raise :class:`GenotypeError` unless ``tree`` is a derivation tree of ``expression``.

    Checks: the root derives the start symbol; every node's rule is an alternative
    of its tag in the grammar of ``expression`` (so ADF only in the vertical one);
    the children are the right-hand side's nonterminals in order; k is in range.
    """
    rules = rules if rules is not None else default_rules()
    if tree.alt.lhs != rules.start:
        raise GenotypeError(f"the {expression} tree's root is {tree.tag}, not {rules.start}")
    for node in tree.preorder():
        alt = node.alt
        if alt not in rules.alternatives(alt.lhs, expression):
            raise GenotypeError(f"rule {alt} is not a rule of the {expression} grammar")
        tags = tuple(c.alt.lhs for c in node.children)
        if tags != rules.nonterminal_children(alt):
            raise GenotypeError(f"rule {alt} has children {tags}")
        span = rules.int_range(alt)
        if span is None:
            if node.k is not None:
                raise GenotypeError(f"rule {alt} carries k={node.k}")
        elif node.k is None or not span[0] <= node.k <= span[1]:
            raise GenotypeError(f"rule {alt} has k={node.k}, not in {span[0]}..{span[1]}")


# -- the S-expression writer (the parsers are in snakebot.gp.formats) ----------------------


def format_k(k: int) -> str:
    """The decimal text of k/10: 0 -> "0", 5 -> "0.5", 13 -> "1.3", 20 -> "2"."""
    whole, tenth = divmod(k, INT_SCALE)
    return str(whole) if tenth == 0 else f"{whole}.{tenth}"


def to_sexpr(tree: Node) -> str:
    """The prefix S-expression of a tree rooted at GP or at any STM."""
    parts: list[str] = []
    _sexpr(tree, parts)
    return "".join(parts)


def _sexpr(node: Node, out: list[str]) -> None:
    while len(node.children) == 1 and len(node.alt.rhs) == 1:
        node = node.children[0]  # GP -> STM, STM -> X: no symbol of their own
    kids = node.children
    if kids:  # X -> OP STM ...
        out.append("(")
        out.append(kids[0].alt.rhs[0])
        for arg in kids[1:]:
            out.append(" ")
            _sexpr(arg, out)
        out.append(")")
    elif node.k is not None:
        out.append(format_k(node.k))
    else:
        out.append(node.alt.rhs[0])
