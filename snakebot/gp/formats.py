"""Text forms of one expression tree: prefix S-expressions, XML of the DOM, infix.

S-expressions follow Fig. 6 of the paper, e.g. ``(- (sqrt (+ 1.5708 time)) segment_id)``.
Functions: ``sin cos nop - sqr sqrt`` (one operand; the unary minus ``(- x)`` may
also be written ``(neg x)``, and is always written ``(- x)``) and ``+ - * /`` (two
operands). Terminals: ``time``, ``segment_id``, ``ADF`` (vertical expression
only), the constants k/10 for k = 0..20 written as decimals (``0``, ``0.5``,
``1.3``, ``2``) and ``3.1416``, ``1.5708``.

The XML form is the DOM itself: one element per node named by its tag, with the
rule id in ``rule`` (and ``k`` for rule 8); a node whose rule yields only a
terminal has that terminal as text (informative; it is checked on input).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from decimal import Decimal, InvalidOperation
from functools import lru_cache
from xml.sax.saxutils import escape

from snakebot.config import MAX_TREE_DEPTH
from snakebot.errors import ConfigError, GenotypeError
from snakebot.gp.tree import INT_SCALE, Node, format_k
from snakebot.grammar.cfg import HORIZONTAL, VERTICAL, Alternative, RuleSet, default_rules

#: Input aliases of function symbols: (alias, arity) -> grammar terminal.
ALIASES = {("neg", 1): "-"}

_TOKEN = re.compile(r"\(|\)|[^\s()]+")


class Codec:
    """How statements of a rule set map to S-expression symbols (built from the rules).

    It is also the check of the shape every GP reader and writer assumes (a one-line
    :class:`ConfigError` naming the file and line of the rule that breaks it): the start
    symbol rewrites to the statement alone; every statement alternative is ``STM -> X``;
    each ``X`` is either one ``X -> OP STM ...`` whose ``OP`` alternatives are single
    terminals (the functions) or a list of single terminals (variables, numbers, one
    integer range a..b); no function, variable or constant is defined twice.
    """

    def __init__(self, rules: RuleSet) -> None:
        self.rules = rules
        stm = rules.statement
        self.functions: dict[tuple[str, int], tuple[Alternative, Alternative, Alternative]] = {}
        self.leaves: dict[str, tuple[Alternative, Alternative]] = {}
        self.numbers: dict[Decimal, tuple[Alternative, Alternative]] = {}
        self.int_leaf: tuple[Alternative, Alternative, int, int] | None = None
        _check_start(rules)
        for stm_alt in _all_alternatives(rules, stm):
            kids = rules.nonterminal_children(stm_alt)
            if len(stm_alt.rhs) != 1 or len(kids) != 1:
                raise ConfigError(
                    f"{rules.where(stm_alt.rule_id)}: {stm_alt} is not of the form {stm} -> X "
                    "(one nonterminal)"
                )
            (x,) = kids
            x_alts = _all_alternatives(rules, x)
            if len(x_alts) == 1 and rules.is_nonterminal(x_alts[0].rhs[0]):
                x_alt = x_alts[0]
                op, *args = x_alt.rhs
                if not args or any(a != stm for a in args):
                    raise ConfigError(
                        f"{rules.where(x_alt.rule_id)}: {x_alt} is not of the form "
                        f"X -> OP {stm} .. (a function nonterminal, then its operands)"
                    )
                for op_alt in _all_alternatives(rules, op):
                    if len(op_alt.rhs) != 1 or rules.is_nonterminal(op_alt.rhs[0]):
                        raise ConfigError(
                            f"{rules.where(op_alt.rule_id)}: {op_alt} is not a single "
                            "terminal (a function's name)"
                        )
                    key = (op_alt.rhs[0], len(args))
                    if key in self.functions:
                        first = self.functions[key][2].rule_id
                        raise ConfigError(
                            f"{rules.where(op_alt.rule_id)}: function {key[0]!r} of {key[1]} "
                            f"operand(s) is defined twice (also rule {first})"
                        )
                    self.functions[key] = (stm_alt, x_alt, op_alt)
                continue
            for x_alt in x_alts:
                where = rules.where(x_alt.rule_id)
                if len(x_alt.rhs) != 1 or rules.is_nonterminal(x_alt.rhs[0]):
                    raise ConfigError(
                        f"{where}: {x_alt} is not a single terminal (a variable or a constant)"
                    )
                span = rules.int_range(x_alt)
                if span is not None:
                    if self.int_leaf is not None:
                        raise ConfigError(
                            f"{where}: a second integer range (also rule "
                            f"{self.int_leaf[1].rule_id}); a grammar has at most one"
                        )
                    self.int_leaf = (stm_alt, x_alt, span[0], span[1])
                    continue
                symbol = x_alt.rhs[0]
                number = decimal_of(symbol)
                seen = self.numbers.get(number) if number is not None else self.leaves.get(symbol)
                if seen is not None:
                    raise ConfigError(
                        f"{where}: {symbol} is defined twice (also rule {seen[1].rule_id})"
                    )
                if number is not None:
                    self.numbers[number] = (stm_alt, x_alt)
                else:
                    self.leaves[symbol] = (stm_alt, x_alt)
        if self.int_leaf is not None:  # a number the range also gives: which rule reads it?
            stm_alt, x_alt, lo, hi = self.int_leaf
            for number, (_stm, other) in self.numbers.items():
                scaled = number * INT_SCALE
                if scaled == scaled.to_integral_value() and lo <= int(scaled) <= hi:
                    raise ConfigError(
                        f"{rules.where(other.rule_id)}: the constant {other.rhs[0]} is also "
                        f"k/{INT_SCALE} of the range of rule {x_alt.rule_id}"
                    )

    def constants_text(self) -> str:
        """The constants the grammar can write, for messages: the integer range as k/INT_SCALE,
        then the numbers."""
        parts = []
        if self.int_leaf is not None:
            lo, hi = self.int_leaf[2], self.int_leaf[3]
            parts.append(
                f"{format_k(lo)}, {format_k(lo + 1)}, ..., {format_k(hi)} "
                f"(k/{INT_SCALE} for k = {lo}..{hi})"
            )
        parts.extend(sorted((str(n) for n in self.numbers), key=Decimal))
        return ", ".join(parts)

    def function_names(self) -> list[str]:
        """The function symbols of the grammar, in file order, then their input aliases."""
        names: list[str] = []
        for name, _arity in self.functions:
            if name not in names:
                names.append(name)
        return names + [alias for alias, arity in self.aliases()]

    def aliases(self) -> list[tuple[str, int]]:
        """The input aliases whose function this grammar has."""
        return [(n, a) for (n, a), target in ALIASES.items() if (target, a) in self.functions]


@lru_cache(maxsize=8)
def codec(rules: RuleSet | None = None) -> Codec:
    """The codec of ``rules`` (None: the packaged grammar), built once per rule set."""
    return Codec(rules if rules is not None else default_rules())


def _all_alternatives(rules: RuleSet, lhs: str) -> tuple[Alternative, ...]:
    """The alternatives of ``lhs`` in either expression, in file order."""
    return tuple(a for a in rules.all_rules if a.lhs == lhs)


def _check_start(rules: RuleSet) -> None:
    """Both expressions start with the start symbol rewritten to the statement alone."""
    for expression in (HORIZONTAL, VERTICAL):
        alts = rules.alternatives(rules.start, expression)
        if len(alts) != 1 or alts[0].rhs != (rules.statement,):
            where = rules.where(alts[0].rule_id) if alts else rules.source
            raise ConfigError(
                f"{where}: the start symbol {rules.start} (the first rule's) must have the one "
                f"alternative {rules.start} ::= {rules.statement} in the {expression} expression"
            )


def decimal_of(text: str) -> Decimal | None:
    """The number a terminal symbol writes (``"3.1416"``), None if it is no number."""
    if not text or not (text[0].isdigit() or text[0] in "+-."):
        return None
    try:
        value = Decimal(text)
    except InvalidOperation:
        return None
    return value if value.is_finite() else None


# -- S-expressions ---------------------------------------------------------------------


class _Parser:
    def __init__(self, text: str, expression: str, rules: RuleSet, label: str) -> None:
        self.text = text
        self.expression = expression
        self.rules = rules
        self.codec = codec(rules)
        self.label = label
        self.tokens = [(m.group(0), m.start()) for m in _TOKEN.finditer(text)]
        self.i = 0

    def fail(self, message: str, position: int | None = None) -> GenotypeError:
        if position is None:
            position = len(self.text)
        return GenotypeError(f"{self.label}: {message} at column {position + 1}")

    def found(self) -> str:
        if self.i >= len(self.tokens):
            return "end of input"
        return repr(self.tokens[self.i][0])

    def where(self) -> int:
        return self.tokens[self.i][1] if self.i < len(self.tokens) else len(self.text)

    def parse(self) -> Node:
        if not self.tokens:
            raise self.fail("expected an expression, found end of input", 0)
        stm = self.statement(0)
        if self.i < len(self.tokens):
            token, pos = self.tokens[self.i]
            raise self.fail(f"expected end of input after the expression, found {token!r}", pos)
        start = self.rules.alternatives(self.rules.start, self.expression)
        return Node(start[0], (stm,))

    def statement(self, nesting: int) -> Node:
        if self.i >= len(self.tokens):
            raise self.fail("expected an expression, found end of input")
        token, pos = self.tokens[self.i]
        if token == ")":
            raise self.fail("expected an expression, found ')'", pos)
        self.i += 1
        if token != "(":
            return self.leaf(token, pos)
        if nesting >= MAX_TREE_DEPTH:
            raise self.fail(f"expression nested more than {MAX_TREE_DEPTH} deep", pos)
        if self.i >= len(self.tokens) or self.tokens[self.i][0] in "()":
            raise self.fail(
                f"expected a function name after '(', found {self.found()}; "
                f"functions are {', '.join(self.codec.function_names())}",
                self.where(),
            )
        name, name_pos = self.tokens[self.i]
        self.i += 1
        arities = sorted(a for (n, a) in self.codec.functions if n == name)
        arities += sorted(a for (n, a) in self.codec.aliases() if n == name)
        if not arities:
            raise self.fail(
                f"unknown function {name!r}; functions are "
                f"{', '.join(self.codec.function_names())}",
                name_pos,
            )
        args: list[Node] = []
        most = max(arities)
        while len(args) < most:
            if self.i < len(self.tokens) and self.tokens[self.i][0] == ")" and len(args) in arities:
                break
            if self.i >= len(self.tokens) or self.tokens[self.i][0] == ")":
                ordinal = ("first", "second", "third")[min(len(args), 2)]
                raise self.fail(
                    f"expected the {ordinal} operand of {name!r}, found {self.found()}",
                    self.where(),
                )
            args.append(self.statement(nesting + 1))
        if self.i >= len(self.tokens) or self.tokens[self.i][0] != ")":
            count = " or ".join(str(a) for a in arities)
            noun = "operand" if arities == [1] else "operands"
            raise self.fail(
                f"expected ')' closing {name!r} (it takes {count} {noun}), found {self.found()}",
                self.where(),
            )
        self.i += 1
        symbol = ALIASES.get((name, len(args)), name)
        stm_alt, x_alt, op_alt = self.codec.functions[(symbol, len(args))]
        self.check(stm_alt, name, name_pos)
        return Node(stm_alt, (Node(x_alt, (Node(op_alt),) + tuple(args)),))

    def leaf(self, token: str, pos: int) -> Node:
        entry = self.codec.leaves.get(token)
        if entry is not None:
            stm_alt, x_alt = entry
            if not self.rules.in_expression(x_alt, self.expression):
                only = [e for e in (HORIZONTAL, VERTICAL) if self.rules.in_expression(x_alt, e)]
                raise self.fail(
                    f"{token} is allowed only in the {' and '.join(only)} expression, "
                    f"not in the {self.expression} one",
                    pos,
                )
            self.check(stm_alt, token, pos)
            return Node(stm_alt, (Node(x_alt),))
        number = decimal_of(token)
        if number is None:
            variables = [
                name
                for name, (_s, x_alt) in self.codec.leaves.items()
                if self.rules.in_expression(x_alt, self.expression)
            ]
            raise self.fail(
                f"unknown symbol {token!r}; expected '(', a variable "
                f"({', '.join(variables)}) or a constant",
                pos,
            )
        entry = self.codec.numbers.get(number)
        if entry is not None:
            stm_alt, x_alt = entry
            self.check(stm_alt, token, pos)
            return Node(stm_alt, (Node(x_alt),))
        if self.codec.int_leaf is not None:
            stm_alt, x_alt, lo, hi = self.codec.int_leaf
            scaled = number * INT_SCALE
            if scaled == scaled.to_integral_value() and lo <= int(scaled) <= hi:
                self.check(stm_alt, token, pos)
                return Node(stm_alt, (Node(x_alt, (), int(scaled)),))
        raise self.fail(
            f"constant {token} is not in the grammar; the constants are "
            f"{self.codec.constants_text()}",
            pos,
        )

    def check(self, alt: Alternative, token: str, pos: int) -> None:
        if not self.rules.in_expression(alt, self.expression):
            raise self.fail(f"{token!r} is not allowed in the {self.expression} expression", pos)


def parse_sexpr(
    text: str, expression: str = HORIZONTAL, rules: RuleSet | None = None, label: str | None = None
) -> Node:
    """Parse a prefix S-expression into a tree rooted at GP.

    Raises :class:`GenotypeError` naming the column and what was expected.
    """
    rules = rules if rules is not None else default_rules()
    if not isinstance(text, str):
        raise GenotypeError(f"expected an S-expression string, got {type(text).__name__}")
    return _Parser(text, expression, rules, label or f"{expression} expression").parse()


# -- infix -------------------------------------------------------------------------------

_PRECEDENCE = {"+": 1, "-": 1, "*": 2, "/": 2}


def to_infix(tree: Node) -> str:
    """A rendering for people: ``0.5 * sin(0.7 * segment_id + time)``."""
    return _infix(tree)[0]


def _infix(node: Node) -> tuple[str, int]:
    while len(node.children) == 1 and len(node.alt.rhs) == 1:
        node = node.children[0]
    kids = node.children
    if not kids:
        return (format_k(node.k) if node.k is not None else node.alt.rhs[0]), 9
    op = kids[0].alt.rhs[0]
    args = [_infix(a) for a in kids[1:]]
    if len(args) == 1:
        text, prec = args[0]
        if op == "-":
            return (f"-({text})" if prec < 9 else f"-{text}"), 3
        return f"{op}({text})", 9
    (left, lp), (right, rp) = args
    if op not in _PRECEDENCE:  # a function of one's own: written as a call
        return f"{op}({left}, {right})", 9
    mine = _PRECEDENCE.get(op, 0)
    if lp < mine or lp == 3:
        left = f"({left})"
    if rp <= mine or rp == 3:
        right = f"({right})"
    return f"{left} {op} {right}", mine


# -- XML ---------------------------------------------------------------------------------


def tree_to_xml(tree: Node, indent: str | None = None, level: int = 0) -> str:
    """The XML element of a tree (compact, or indented by ``indent`` per level)."""
    parts: list[str] = []
    _xml(tree, parts, indent, level)
    return "".join(parts)


def _xml(node: Node, out: list[str], indent: str | None, level: int) -> None:
    pad = "\n" + indent * level if indent is not None else ""
    tag = node.alt.lhs
    attrs = f' rule="{node.alt.rule_id}"'
    if node.k is not None:
        attrs += f' k="{node.k}"'
    out.append(f"{pad}<{tag}{attrs}>")
    if node.children:
        for child in node.children:
            _xml(child, out, indent, level + 1)
        out.append(f"{pad}</{tag}>")
    else:
        text = format_k(node.k) if node.k is not None else " ".join(node.alt.rhs)
        out.append(f"{escape(text)}</{tag}>")


#: An S-expression level is three XML elements (STM, its X, the operator's node).
_MAX_XML_DEPTH = 3 * MAX_TREE_DEPTH + 2


def _element_depth(root: ET.Element) -> int:
    """How deep elements nest below ``root`` (without recursion)."""
    deepest = 0
    stack = [(root, 1)]
    while stack:
        el, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in el)
    return deepest


def tree_from_element(
    element: ET.Element, expression: str, rules: RuleSet | None = None, label: str = "XML"
) -> Node:
    """Rebuild a tree from its XML element, checking it against the grammar."""
    rules = rules if rules is not None else default_rules()

    if _element_depth(element) > _MAX_XML_DEPTH:  # before the recursive walk below
        raise GenotypeError(
            f"{label}: elements nested more than {_MAX_XML_DEPTH} deep (a tree deeper "
            f"than {MAX_TREE_DEPTH})"
        )

    def build(el: ET.Element, path: str) -> Node:
        here = f"{path}/{el.tag}"
        rule_id = el.get("rule")
        if rule_id is None:
            raise GenotypeError(f"{label}: element {here} has no 'rule' attribute")
        alt = rules.get(rule_id)
        if alt is None or alt.lhs != el.tag:
            if rules.is_nonterminal(el.tag):
                expected = rules.describe(el.tag, expression)
                raise GenotypeError(
                    f"{label}: element {here} has rule {rule_id!r}, which is not a rule "
                    f"of {el.tag} (expected {expected})"
                )
            raise GenotypeError(f"{label}: {here}: {el.tag!r} is not a nonterminal of the grammar")
        if not rules.in_expression(alt, expression):
            raise GenotypeError(
                f"{label}: {here}: rule {alt} is not allowed in the {expression} expression"
            )
        kids = list(el)
        expected_tags = rules.nonterminal_children(alt)
        got = tuple(k.tag for k in kids)
        if got != expected_tags:
            raise GenotypeError(
                f"{label}: {here} (rule {rule_id}) must contain "
                f"{' '.join(expected_tags) or 'no elements'}, found {' '.join(got) or 'none'}"
            )
        k: int | None = None
        span = rules.int_range(alt)
        if span is not None:
            raw = el.get("k")
            if raw is None or not raw.strip().lstrip("-").isdigit():
                raise GenotypeError(f"{label}: {here} needs an integer attribute k")
            k = int(raw)
            if not span[0] <= k <= span[1]:
                raise GenotypeError(f"{label}: {here}: k={k} is not in {span[0]}..{span[1]}")
        elif el.get("k") is not None:
            raise GenotypeError(f"{label}: {here}: rule {rule_id} takes no k")
        if not kids:
            text = (el.text or "").strip()
            expected = format_k(k) if k is not None else " ".join(alt.rhs)
            if text and text != expected:
                raise GenotypeError(
                    f"{label}: {here} (rule {rule_id}) holds {text!r}, expected {expected!r}"
                )
        return Node(alt, tuple(build(c, here) for c in kids), k)

    if element.tag != rules.start:
        raise GenotypeError(
            f"{label}: the {expression} expression must be a <{rules.start}> element, "
            f"found <{element.tag}>"
        )
    return build(element, "")


def tree_from_xml(text: str, expression: str = HORIZONTAL, rules: RuleSet | None = None) -> Node:
    """Parse the XML of one tree (a ``<GP>`` element)."""
    return tree_from_element(parse_xml_text(text, "XML"), expression, rules)


def parse_xml_text(text: str, label: str) -> ET.Element:
    """Parse genotype XML safely: DTDs and entities are refused, and malformed XML is a
    :class:`GenotypeError` naming ``label``, the line and the column."""
    if "<!DOCTYPE" in text or "<!ENTITY" in text:
        raise GenotypeError(f"{label}: DTDs and entities are not allowed in genotype XML")
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        line, column = exc.position
        raise GenotypeError(
            f"{label}: malformed XML at line {line}, column {column + 1}: {exc.msg}"
        ) from None
