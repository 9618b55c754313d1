"""The operators a config names: :class:`OperatorChoice` (a name with parameters),
the built-in names by kind, and the checks of a name's form (nothing is imported
here: reading a config runs none of the code it names)."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from snakebot.config.checks import number, require, show
from snakebot.errors import ConfigError


@dataclass(frozen=True)
class OperatorChoice:
    """An operator named with parameters, ``{name: pkg.mod:fn, params: {step: 2}}``, and,
    among several mutations, its ``rate`` (docs/extending.md).

    ``params`` are the keyword arguments it is called with (name, value pairs, sorted;
    a YAML list is a tuple). A name without parameters is kept as the plain name, so a
    config that gives none means, and is written, as before."""

    name: str
    params: tuple[tuple[str, Any], ...] = ()
    rate: float = 1.0

    @property
    def kwargs(self) -> dict[str, Any]:
        """The parameters as the keyword arguments of a call."""
        return dict(self.params)

    def as_data(self, with_rate: bool = False) -> dict[str, Any]:
        """The YAML form: ``{name, params}`` (and ``rate``, among several mutations)."""
        out: dict[str, Any] = {"name": self.name}
        if self.params:
            out["params"] = {k: _plain_param(v) for k, v in self.params}
        if with_rate:
            out["rate"] = self.rate
        return out


#: An operator key's value: a name, or a name with parameters.
Operator = str | OperatorChoice
#: ``evolution.mutation``'s value: one operator, or several with their rates.
Mutations = str | OperatorChoice | tuple[OperatorChoice, ...]
#: ``grammar_functions``' value: (symbol, the function it means) pairs, sorted by symbol.
FunctionBindings = tuple[tuple[str, Operator], ...]


def operator_choices(value: Any, key: str) -> list[tuple[str, OperatorChoice]]:
    """The operators an operator key's value names, each with the key that names it
    (``evolution.mutation``, or ``evolution.mutation[1]`` among several)."""
    if isinstance(value, str):
        return [(key, OperatorChoice(value))]
    if isinstance(value, OperatorChoice):
        return [(key, value)]
    return [(f"{key}[{i}]", choice) for i, choice in enumerate(value)]


def operator_name(value: Any) -> str:
    """The name of an operator key's value (the first one's among several)."""
    return operator_choices(value, "")[0][1].name


#: The operators snakegp brings, by kind (:mod:`snakebot.evolution.operators` defines
#: them; the fitnesses :mod:`snakebot.measures`); any other value of an operator key is
#: ``package.module:function``.
BUILT_IN_OPERATORS: dict[str, tuple[str, ...]] = {
    "initialization": ("ramped", "grammar"),
    "selection": ("tournament", "parsimony"),
    "crossover": ("subtree", "none"),
    "mutation": ("grammar",),
    "fitness": ("distance", "velocity_along"),
}


def choice_parts(choice: str | OperatorChoice) -> tuple[str, tuple[tuple[str, Any], ...]]:
    """An operator value's name and parameters, whether it is a plain name or an
    :class:`OperatorChoice`."""
    if isinstance(choice, OperatorChoice):
        return choice.name, choice.params
    return choice, ()


def is_qualified_name(value: Any) -> bool:
    """Whether ``value`` has the form ``package.module:function`` (identifiers only;
    whether it imports is for the commands that run it)."""
    if not isinstance(value, str):
        return False
    module_name, _, attribute = value.partition(":")
    names = [*module_name.split("."), *attribute.split(".")]
    return bool(attribute) and all(n.isidentifier() for n in names)


def check_operator(kind: str, value: str, key: str) -> None:
    """Refuse an operator ``value`` of ``kind`` that is neither built in nor of the form
    ``package.module:function`` (ConfigError naming ``key``).

    Only the form: reading a config never imports what it names, so reading someone
    else's experiment runs none of its code. The commands that make offspring import
    it, once the config is accepted (:func:`snakebot.evolution.operators.load_operator`,
    which also checks it is a function of the operator's signature and takes the
    parameters given)."""
    if value in BUILT_IN_OPERATORS[kind]:
        return
    if not is_qualified_name(value):
        choices = ", ".join(BUILT_IN_OPERATORS.get(kind, ()))
        raise ConfigError(
            f"config key '{key}' must be a built-in {kind} ({choices}) or "
            f"package.module:function, got {show(value)}"
        )


#: What a symbol of one's own may look like: a word the BNF reader takes as one terminal.
_FUNCTION_SYMBOL = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,39}$")
#: The phenotype's own functions and variables (snakebot.gp.phenotype): not renamed.
RESERVED_SYMBOLS = frozenset({"sin", "cos", "nop", "sqr", "sqrt", "time", "segment_id", "ADF"})


def read_function_bindings(value: Any, key: str) -> FunctionBindings:
    """``grammar_functions``' YAML mapping (symbol -> operator value) as sorted pairs."""
    if not isinstance(value, Mapping):
        raise ConfigError(
            f"config key '{key}' must be a mapping of symbol: package.module:function, "
            f"got {show(value)}"
        )
    pairs = []
    for symbol, given in value.items():
        if not isinstance(symbol, str):
            raise ConfigError(f"config key '{key}' has {show(symbol)}, not a symbol")
        pairs.append((symbol, read_operator(given, f"{key}.{symbol}", several=False)))
    return tuple(sorted(pairs))


def check_function_bindings(bindings: FunctionBindings, key: str = "grammar_functions") -> None:
    """Refuse a symbol that is not a plain word or names one of the phenotype's own, or
    a function not of the form package.module:function (form only: nothing imported)."""
    for symbol, choice in bindings:
        where = f"{key}.{symbol}"
        require(
            bool(_FUNCTION_SYMBOL.match(symbol)),
            where,
            "must be a word of letters, digits and _ (at most 40) to be a grammar symbol",
        )
        require(
            symbol not in RESERVED_SYMBOLS,
            where,
            "names one of the phenotype's own functions or variables; choose another symbol",
        )
        name, _params = choice_parts(choice)
        require(
            is_qualified_name(name), where, f"must be package.module:function, got {show(name)}"
        )


def read_operator(value: Any, key: str, several: bool) -> Any:
    """An operator key's YAML value as its config value: a name stays a name; a mapping
    ``{name, params}`` (``rate`` too, as an item of a list) is an :class:`OperatorChoice`;
    a list (``evolution.mutation`` only) a tuple of them. Only the form is checked here;
    what the names mean, by :meth:`EvolutionConfig.validate` and, for the parameters,
    when the operator is loaded."""
    if isinstance(value, str):
        return value
    if isinstance(value, list | tuple) and several:
        if not value:
            raise ConfigError(f"config key '{key}' must name at least one operator")
        items = tuple(_choice(v, f"{key}[{i}]", True) for i, v in enumerate(value))
        if len(items) == 1 and not items[0].params:
            return items[0].name
        return items[0] if len(items) == 1 else items
    if isinstance(value, Mapping):
        choice = _choice(value, key, False)
        return choice if choice.params else choice.name
    form = "a name, {name: ..., params: {...}}" + (" or a list of them" if several else "")
    raise ConfigError(f"config key '{key}' must be {form}, got {show(value)}")


def _choice(value: Any, key: str, rated: bool) -> OperatorChoice:
    if isinstance(value, str) and rated:
        return OperatorChoice(value)
    if not isinstance(value, Mapping):
        raise ConfigError(
            f"config key '{key}' must be {{name: ..., params: {{...}}}}, got {show(value)}"
        )
    known = ("name", "params", "rate") if rated else ("name", "params")
    unknown = sorted(str(k) for k in set(value) - set(known))
    if unknown:
        raise ConfigError(
            f"unknown config key '{key}.{unknown[0]}' (known keys: {', '.join(known)})"
        )
    name = value.get("name")
    if not isinstance(name, str):
        raise ConfigError(f"config key '{key}.name' must be a string, got {show(name)}")
    params = value.get("params", {})
    if not isinstance(params, Mapping):
        raise ConfigError(f"config key '{key}.params' must be a mapping, got {show(params)}")
    pairs = []
    for param, given in params.items():
        if not isinstance(param, str) or not param.isidentifier():
            raise ConfigError(f"config key '{key}.params' has {show(param)}, not a keyword name")
        pairs.append((param, _param(given, f"{key}.params.{param}")))
    rate = value.get("rate", 1.0)
    if rated:
        rate = number(rate, f"{key}.rate")
        require(0 < rate <= 1e9, f"{key}.rate", f"must be > 0, got {show(rate)}")
    return OperatorChoice(name, tuple(sorted(pairs)), rate)


def _param(value: Any, key: str) -> Any:
    """A parameter's value: a YAML scalar or a list of them (kept as a tuple, so a
    config stays hashable); numbers finite."""
    if isinstance(value, list | tuple):
        return tuple(_param(v, f"{key}[{i}]") for i, v in enumerate(value))
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"config key '{key}' must be finite, got {show(value)}")
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise ConfigError(
        f"config key '{key}' must be a number, string, true/false or a list "
        f"of them, got {show(value)}"
    )


def _plain_param(value: Any) -> Any:
    return [_plain_param(v) for v in value] if isinstance(value, tuple) else value
