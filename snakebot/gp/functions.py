"""Functions of one's own in a grammar: a terminal symbol of the BNF file given a meaning.

A grammar file may name, where it names ``sin`` or ``+``, a function the phenotype
does not have (``OP1 ::= sin | cos | tanh``). The symbol is then bound to a function
of one or two operands:

* from a config, ``grammar_functions: {tanh: mylab.functions:tanh}`` (or a name with
  ``params``): a :class:`NamedFunction`, imported only when a program is evaluated:
  export, top and show-grammar run none of its code, and report runs it only to show
  the best programs' values, and without it (not importable) shows them by symbol;
* from Python, :func:`bind_functions` with a callable: a :class:`PythonFunction`.

The rule set carries the binding on the alternatives that yield the symbol
(:meth:`RuleSet.with_functions`), so every tree read or made with those rules
evaluates the same way wherever it goes (fitness, best-of-run, replay, readable).

What a function gets and must give: numpy float64 arrays that broadcast to the
(steps, joints) grid (read-only: return a new array), one value per grid point, of
the operands' broadcast shape (a single value is taken as that value everywhere, as
a constant is). Like the protected operators, its result is kept finite: NaN becomes
0, +-inf and everything beyond +-1e6 becomes +-1e6. What it raises, or a result of
another shape, is an :class:`OperatorError` naming it.
A function must be deterministic for a recorded fitness to be recomputable.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from snakebot.code import call_checked, check_signature, import_operator
from snakebot.config import FunctionBindings, choice_parts
from snakebot.errors import ConfigError, OperatorError
from snakebot.gp.phenotype import BOUND
from snakebot.grammar.cfg import RuleSet

#: The positional arguments a function of each arity is called with.
OPERANDS = {1: ("x",), 2: ("x", "y")}


@dataclass(frozen=True)
class NamedFunction:
    """A symbol bound to ``package.module:function`` (with keyword ``params``): imported
    and its signature checked on first use. Picklable: it holds names only."""

    symbol: str
    name: str
    params: tuple[tuple[str, Any], ...] = ()
    key: str = ""  # the config key that binds it, for messages

    @property
    def label(self) -> str:
        """How messages name the binding: its config key and the function's name."""
        return f"{self.key or 'grammar_functions.' + self.symbol} ({self.name})"

    def callable(self, arity: int) -> Callable[..., Any]:
        """The imported function, checked to take ``arity`` operands and the params."""
        return _imported(
            self.name, self.key or f"grammar_functions.{self.symbol}", arity, self.params
        )

    def evaluate(self, operands: list[tuple[Any, float]]) -> tuple[Any, float]:
        """What the phenotype's evaluator calls (:func:`call_function`)."""
        return call_function(self, operands)


@dataclass(frozen=True)
class PythonFunction:
    """A symbol bound to a Python callable (a notebook's ``np.tanh``)."""

    symbol: str
    function: Callable[..., Any] = field(compare=False)

    @property
    def label(self) -> str:
        """How messages name the binding."""
        return f"the function bound to {self.symbol!r}"

    def callable(self, arity: int) -> Callable[..., Any]:
        """The bound callable (``arity`` is not checked: the caller gave it)."""
        return self.function

    def evaluate(self, operands: list[tuple[Any, float]]) -> tuple[Any, float]:
        """What the phenotype's evaluator calls (:func:`call_function`)."""
        return call_function(self, operands)


OwnFunction = NamedFunction | PythonFunction


def _imported(
    name: str, key: str, arity: int, params: tuple[tuple[str, Any], ...]
) -> Callable[..., Any]:
    # Looked up anew on every call (a dictionary hit once imported), so a module
    # reloaded in a notebook runs its new code, which is what a new experiment records;
    # only the signature check is remembered, per function object.
    return _checked(import_operator(name, key), name, key, arity, params)


@lru_cache(maxsize=64)
def _checked(
    found: Callable[..., Any],
    name: str,
    key: str,
    arity: int,
    params: tuple[tuple[str, Any], ...],
) -> Callable[..., Any]:
    kind = f"grammar function of {arity} operand{'s' if arity != 1 else ''}"
    check_signature(kind, found, name, key, OPERANDS[arity], dict(params))
    if not params:
        return found
    kwargs = dict(params)
    return lambda *operands: found(*operands, **kwargs)


def call_function(function: OwnFunction, operands: list[tuple[Any, float]]) -> tuple[Any, float]:
    """``function`` of the evaluator's (value, bound) operands, as the evaluator's
    (value, bound): a float for float operands, else an array of their broadcast shape."""
    arrays = [np.asarray(value, dtype=np.float64) for value, _bound in operands]
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    found = function.callable(len(arrays))
    result = call_checked(found, function.label, *arrays)
    out = call_checked(np.asarray, function.label, result, dtype=np.float64)  # a bad type too
    if out.shape != shape:
        if out.size != 1:
            raise OperatorError(
                f"{function.label} returned shape {out.shape} for operands of shape {shape}: "
                "it must return one value per grid point"
            )
        out = np.full(shape, out.reshape(()))
    out = np.clip(np.nan_to_num(out, nan=0.0, posinf=BOUND, neginf=-BOUND), -BOUND, BOUND)
    if all(value.__class__ is float for value, _bound in operands):
        scalar = float(out.reshape(-1)[0])
        return scalar, abs(scalar)
    return out, float(np.max(np.abs(out))) if out.size else 0.0


def bound_functions(bindings: FunctionBindings) -> dict[str, NamedFunction]:
    """A config's ``grammar_functions`` as symbol -> :class:`NamedFunction` (nothing
    imported)."""
    out = {}
    for symbol, choice in bindings:
        name, params = choice_parts(choice)
        out[symbol] = NamedFunction(symbol, name, params, f"grammar_functions.{symbol}")
    return out


def bind_functions(
    rules: RuleSet, functions: Mapping[str, OwnFunction | Callable[..., Any]]
) -> RuleSet:
    """``rules`` with each symbol of ``functions`` meaning that function; a callable is
    bound as a :class:`PythonFunction`. A symbol the rules do not use as a function is
    a ConfigError naming it."""
    if not functions:
        return rules
    meanings: dict[str, OwnFunction] = {}
    for symbol, function in functions.items():
        if isinstance(function, NamedFunction | PythonFunction):
            meanings[symbol] = function
        elif callable(function):
            meanings[symbol] = PythonFunction(symbol, function)
        else:
            raise ConfigError(f"grammar function {symbol!r}: {function!r} is not callable")
    return rules.with_functions(meanings)


def require_functions(rules: RuleSet) -> None:
    """Import every function ``rules`` bind and check it takes the operands the grammar
    gives it (before a run begins: a wrong signature is a ConfigError now, not a
    failure at generation 1)."""
    from snakebot.gp.formats import codec

    for (symbol, arity), (_stm, _x, op_alt) in codec(rules).functions.items():
        function = op_alt.meaning
        if function is None:
            continue
        found = function.callable(arity)
        if isinstance(function, PythonFunction):
            try:
                inspect.signature(found).bind(*OPERANDS[arity])
            except (TypeError, ValueError):
                if not _builtin_ufunc(found, arity):
                    raise ConfigError(
                        f"grammar function {symbol!r}: {found!r} cannot take {arity} "
                        f"operand{'s' if arity != 1 else ''}"
                    ) from None


def _builtin_ufunc(found: Any, arity: int) -> bool:
    """numpy's ufuncs have no signature inspect can read; their ``nin`` says it."""
    return isinstance(found, np.ufunc) and found.nin == arity
