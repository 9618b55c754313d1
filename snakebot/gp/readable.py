"""Evolved expressions as a person reads them: S-expression, infix, and simplified with sympy.

Each grammar primitive becomes the sympy construct with evaluate.py's meaning:
``sin cos + - *`` as they are, ``sqr x`` -> ``x**2``, ``sqrt x`` -> ``sqrt(Abs(x))``,
``nop x`` -> ``x``, the constants k/10, 3.1416 and 1.5708 as exact rationals (3.1416
is not pi), ``time`` and ``segment_id`` as non-negative integer symbols and ``ADF``
(vertical expression) as a real symbol standing for the horizontal expression's
unclamped value. The two protections that have no sympy equivalent stay opaque
functions, which sympy simplifies inside but never through:

* ``pdiv(x, y)``: x / y, or 1 where |y| < 1e-6 (the protected division);
* ``clip(x)``: x clipped to [-1e6, 1e6] (after every ``+ - * / sqr``).

A function of one's own (:mod:`snakebot.gp.functions`) is an opaque sympy function
of its symbol, ``tanh(x)``, clipped where its values reach the bound.

Like evaluate.py, which skips a clip its bounds show to be idle, a protection is
written only where it acts on the evaluation grid (steps x joints, the only
values ``time`` and ``segment_id`` take): a division whose divisor never comes
within 1e-6 of 0 on the grid is a plain ``x / y``, a clip that never reaches
1e6 is left out. The decision uses evaluate.py's own values of each subtree, so
it is exact for the tables the simulator gets. The final clamp of the angle
tables to [-limit, limit] is not part of an expression (ADF reads the unclamped
value); :attr:`ReadableExpression.clamped` says on what share of the grid it acts.

Simplification is bounded in time, and does not depend on the machine's speed
(so programs.md is the same on every machine): ``sympy.simplify`` is not used,
because its trigsimp step can take minutes on a 10-operation expression. Instead
an expression with at most :data:`SIMPLIFY_MAX_OPS` operations is rewritten by
sympy's cheap exact steps (factor_terms, powsimp, together, normal, cancel,
expand_mul) and the shortest result kept (0.35 s at most over the 400 expressions
of 200 random full depth-8 genotypes); a bigger one keeps sympy's automatic
canonical form (constants folded, like terms collected) and is marked
``simplified_ok=False``. Trigonometric identities (sin^2 + cos^2 = 1) are
therefore not applied.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal
from typing import Any

import numpy as np
import sympy as sp

from snakebot.errors import ConfigError
from snakebot.gp.formats import to_infix
from snakebot.gp.genotype import Genotype
from snakebot.gp.phenotype import BOUND, DIVISION_EPS, raw_values, tree_values
from snakebot.gp.tree import INT_SCALE, Node, to_sexpr
from snakebot.grammar.cfg import HORIZONTAL, VERTICAL

#: Expressions with more operations (sympy.count_ops) than this are shown as built.
#: The grammar's trees (size <= 60) rarely exceed it.
SIMPLIFY_MAX_OPS = 60
#: Significant digits of the numbers in the displayed forms (the exact value is kept).
DISPLAY_DIGITS = 6

TIME = sp.Symbol("time", integer=True, nonnegative=True)
SEGMENT = sp.Symbol("segment_id", integer=True, nonnegative=True)
ADF = sp.Symbol("ADF", real=True)
SYMBOLS = {"time": TIME, "segment_id": SEGMENT, "ADF": ADF}
_LATEX_NAMES = {TIME: "t", SEGMENT: "j", ADF: r"\mathrm{ADF}"}


class pdiv(sp.Function):  # noqa: N801  (named as it is printed)
    """Protected division: x / y, or 1 where |y| < 1e-6."""

    nargs = 2
    is_extended_real = True

    @classmethod
    def eval(cls, x: sp.Expr, y: sp.Expr) -> sp.Expr | None:
        """sympy's evaluation: 1 for ``pdiv(x, x)``, the quotient or 1 for a number ``y``."""
        if x == y:
            return sp.Integer(1)  # x / x where |x| >= 1e-6, 1 elsewhere
        if y.is_number and y.is_comparable:
            return sp.Integer(1) if abs(float(y)) < DIVISION_EPS else x / y
        return None


class clip(sp.Function):  # noqa: N801
    """x clipped to [-1e6, 1e6], the bound of every intermediate value."""

    nargs = 1
    is_extended_real = True

    @classmethod
    def eval(cls, x: sp.Expr) -> sp.Expr | None:
        """sympy's evaluation: a number clipped; ``clip(clip(x))`` is ``clip(x)``."""
        if isinstance(x, clip):
            return x
        if x.is_number and x.is_comparable:
            return sp.Max(sp.Min(x, sp.Integer(int(BOUND))), -sp.Integer(int(BOUND)))
        return None


def _numpy_pdiv(x: Any, y: Any) -> np.ndarray:
    x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    out = np.ones(x.shape)
    np.divide(x, y, out=out, where=np.abs(y) >= DIVISION_EPS)
    return out


def _numpy_clip(x: Any) -> np.ndarray:
    return np.clip(np.asarray(x, dtype=np.float64), -BOUND, BOUND)


#: What lambdify calls for the opaque functions.
NUMPY_FUNCTIONS = {"pdiv": _numpy_pdiv, "clip": _numpy_clip}


@dataclass(frozen=True)
class ReadableExpression:
    """The three forms of one expression, and the sympy values behind them."""

    expression: str  # "horizontal" | "vertical"
    sexpr: str
    infix: str
    simplified: str  # sympy form, numbers to DISPLAY_DIGITS significant digits
    latex: str
    value: sp.Expr  # exact, as built (protections where they act on the grid)
    simplified_value: sp.Expr  # exact, after simplification
    simplified_ok: bool  # False: over SIMPLIFY_MAX_OPS, shown as built
    clamped: float  # share of the grid where the joint limit clamps the angle


@dataclass(frozen=True)
class ReadableGenotype:
    """Both expressions of a genotype, read on a steps x joints grid with a joint limit."""

    horizontal: ReadableExpression
    vertical: ReadableExpression
    steps: int
    joints: int
    limit: float

    def expressions(self) -> tuple[ReadableExpression, ReadableExpression]:
        """The (horizontal, vertical) expressions."""
        return self.horizontal, self.vertical


def readable(
    genotype: Genotype, steps: int = 180, joints: int = 14, limit: float = math.pi / 4
) -> ReadableGenotype:
    """Both expressions of ``genotype`` in the three forms, on a steps x joints grid.

    A program whose grammar functions of one's own cannot be imported here (reading
    someone's experiment without their code) is still shown: every protection is
    written where it could act (the grid cannot say where it does), nothing is
    simplified, and the clamped share is NaN (unknown)."""
    raw_h: np.ndarray | None
    raw_v: np.ndarray | None
    try:
        raw_h, raw_v = raw_values(genotype, steps, joints)
    except ConfigError:  # an own function's code is not importable: no grid values
        if not _uses_own_function(genotype):
            raise
        raw_h = raw_v = None
    shape = (steps, joints)
    adf = None if raw_h is None else np.broadcast_to(raw_h, shape)
    forms = []
    for expression, tree, raw, env_adf in (
        (HORIZONTAL, genotype.horizontal, raw_h, None),
        (VERTICAL, genotype.vertical, raw_v, adf),
    ):
        on_grid = raw is not None
        value = _Builder(steps, joints, env_adf, on_grid).build(tree)
        simplified, ok = simplify_bounded(value) if on_grid else (value, False)
        clamped = math.nan
        if raw is not None:
            clamped = float(np.mean(np.abs(np.broadcast_to(raw, shape)) > limit))
        forms.append(
            ReadableExpression(
                expression=expression,
                sexpr=to_sexpr(tree),
                infix=to_infix(tree),
                simplified=display_text(simplified),
                latex=display_latex(simplified),
                value=value,
                simplified_value=simplified,
                simplified_ok=ok,
                clamped=clamped,
            )
        )
    return ReadableGenotype(forms[0], forms[1], steps, joints, limit)


class _Builder:
    """Tree -> sympy, asking evaluate.py where a protection acts on the grid."""

    def __init__(
        self, steps: int, joints: int, adf: np.ndarray | None, on_grid: bool = True
    ) -> None:
        self.steps = steps
        self.joints = joints
        self.adf = adf
        self.on_grid = on_grid  # False: the values are unknown, every protection written

    def grid(self, node: Node) -> np.ndarray:
        """evaluate.py's values of ``node`` on the grid."""
        return tree_values(node, self.steps, self.joints, adf=self.adf)

    def build(self, node: Node) -> sp.Expr:
        statement = node
        while len(node.children) == 1 and len(node.alt.rhs) == 1:
            node = node.children[0]  # GP -> STM, STM -> X
        kids = node.children
        if not kids:
            return _leaf(node)
        op = kids[0].alt.rhs[0]
        args = [self.build(k) for k in kids[1:]]
        if kids[0].alt.meaning is not None:
            # A function of one's own: sympy knows nothing of it, so it stays an opaque
            # function of its symbol (clipped where its values reach the bound).
            return self.clipped(sp.Function(op, real=True)(*args), statement)
        if len(args) == 1:
            (x,) = args
            unary = {
                "sin": sp.sin,
                "cos": sp.cos,
                "nop": lambda a: a,
                "-": lambda a: -a,
                "sqr": lambda a: a**2,
                "sqrt": lambda a: sp.sqrt(sp.Abs(a)),
            }
            value = unary[op](x)
            return self.clipped(value, statement) if op == "sqr" else value
        x, y = args
        if op == "+":
            value = x + y
        elif op == "-":
            value = x - y
        elif op == "*":
            value = x * y
        elif op == "/":
            guard = not self.on_grid or float(np.min(np.abs(self.grid(kids[2])))) < DIVISION_EPS
            if y.is_number:  # decided by evaluate.py's float, not by the exact value
                value = sp.Integer(1) if guard else x / y
            else:
                value = pdiv(x, y) if guard else x / y
        else:
            raise ValueError(f"no sympy meaning for the operator {op!r}")
        return self.clipped(value, statement)

    def clipped(self, value: sp.Expr, statement: Node) -> sp.Expr:
        """``clip(value)`` if evaluate.py's value of the statement reaches the bound."""
        if value.is_number:
            return clip(value)
        if not self.on_grid:
            return clip(value)
        reaches = float(np.max(np.abs(self.grid(statement)))) >= BOUND
        return clip(value) if reaches else value


def _uses_own_function(genotype: Genotype) -> bool:
    """Whether a tree of ``genotype`` holds a function of one's own."""
    return any(
        node.alt.meaning is not None
        for tree in (genotype.horizontal, genotype.vertical)
        for node in tree.preorder()
    )


def _leaf(node: Node) -> sp.Expr:
    if node.k is not None:
        return sp.Rational(node.k, INT_SCALE)
    symbol = node.alt.rhs[0]
    if symbol in SYMBOLS:
        return SYMBOLS[symbol]
    return sp.Rational(str(Decimal(symbol)))


def simplify_bounded(value: sp.Expr) -> tuple[sp.Expr, bool]:
    """The shortest of cheap rewritings of ``value``; (value, False) when it is too big.

    Every step is exact algebra, valid wherever the expression is defined (a plain
    division is written only where its divisor is never 0 on the grid), and cheap:
    its cost grows gently with the size, unlike sympy.simplify's trigsimp.
    """
    ops = sp.count_ops(value)
    if ops > SIMPLIFY_MAX_OPS:
        return value, False
    candidates = [value]
    for step in _CHEAP_STEPS:
        candidates.append(step(value))
    # the first of the shortest, so the choice is deterministic
    return min(candidates, key=sp.count_ops), True


def _normal_inside(value: sp.Expr) -> sp.Expr:
    return sp.bottom_up(value, lambda w: w.normal() if hasattr(w, "normal") else w)


_CHEAP_STEPS = (
    sp.factor_terms,
    sp.powsimp,
    lambda e: sp.together(e, deep=True),
    _normal_inside,
    sp.cancel,
    sp.expand_mul,
)


def _for_display(value: sp.Expr) -> sp.Expr:
    """Numbers as short decimals: constant subexpressions evaluated, exponents kept."""
    if value.is_number:
        if value.is_Integer:
            return value
        number = float(value)
        if number.is_integer() and abs(number) < 1e15:
            return sp.Integer(int(number))
        return sp.Float(f"{number:.{DISPLAY_DIGITS}g}", DISPLAY_DIGITS)
    if not value.args:
        return value
    if value.is_Pow:
        base, exponent = value.args
        return sp.Pow(_for_display(base), exponent)
    return value.func(*(_for_display(a) for a in value.args))


def display_text(value: sp.Expr) -> str:
    """``value`` as text, its numbers rounded to ``DISPLAY_DIGITS`` significant digits."""
    return sp.sstr(_for_display(value), full_prec=False)


def display_latex(value: sp.Expr) -> str:
    """``value`` as LaTeX (``t`` for time, ``j`` for segment_id), numbers rounded for display."""
    return sp.latex(_for_display(value), symbol_names=_LATEX_NAMES, full_prec=False)


def numpy_function(value: sp.Expr, functions: dict[str, Any] | None = None) -> Any:
    """``f(time, segment_id, ADF)`` evaluating ``value`` with numpy (for checks);
    ``functions``: the numpy meaning of each function of one's own, by symbol."""
    modules = [{**NUMPY_FUNCTIONS, **(functions or {})}, "numpy"]
    return sp.lambdify((TIME, SEGMENT, ADF), value, modules=modules)
