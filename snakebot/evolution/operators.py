"""What makes and varies genotypes: the four operator kinds, their built-ins, and
:class:`Operators`, the set one run uses.

Each kind is a typed callable (a Protocol), named in the config by a built-in name
or as ``package.module:function`` (docs/extending.md):

==================  ========================  ==========================================
config key          built-in                  protocol
==================  ========================  ==========================================
``initialization``  ``ramped``, ``grammar``   :class:`Initialization`
``selection``       ``tournament``            :class:`Selection`
``crossover``       ``subtree``, ``none``     :class:`Crossover` (``none``: no crossover)
``mutation``        ``grammar``               :class:`Mutation`
==================  ========================  ==========================================

Every random draw comes from the ``rng`` passed in (the generation's stream), so a
run with a researcher's operator is as reproducible, and resumes as exactly, as one
with the built-ins.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from snakebot.code import (
    CheckedOperator,
    OperatorSource,
    check_params,
    check_signature,
    import_operator,
    operator_source,
)
from snakebot.config import (
    BUILT_IN_OPERATORS,
    EvolutionConfig,
    Mutations,
    Operator,
    OperatorChoice,
    TreeLimits,
    operator_choices,
)
from snakebot.errors import ConfigError, OperatorError, SnakegpError
from snakebot.evolution.selection import (
    Contestant,
    parsimony_problem,
    parsimony_tournament,
    tournament,
)
from snakebot.gp import Genotype, crossover, grammar_population, mutate_at, ramped_population
from snakebot.gp.functions import require_functions
from snakebot.grammar.cfg import Grammar
from snakebot.measures import load_fitness

__all__ = [  # what snakebot.code judges, re-exported where the operators are
    "CheckedOperator",
    "OperatorSource",
    "check_signature",
    "import_operator",
    "operator_source",
]


class Initialization(Protocol):
    """``n`` new genotypes drawn with ``grammar`` within ``limits`` (generation 0)."""

    def __call__(
        self, grammar: Grammar, rng: np.random.Generator, n: int, limits: TreeLimits, /
    ) -> list[Genotype]: ...


class Selection(Protocol):
    """The index of one parent, given the generation's fitnesses in population order
    (``evo`` holds the loop's settings, e.g. ``tournament_size``). A selection whose
    first parameter is named ``individuals`` is given the generation's
    :class:`~snakebot.evolution.selection.Contestant` records instead (genotype,
    fitness, size, depth): :class:`IndividualSelection`."""

    def __call__(
        self, fitness: Sequence[float], rng: np.random.Generator, evo: EvolutionConfig, /
    ) -> int: ...


class IndividualSelection(Protocol):
    """The index of one parent, given the generation's individuals in population order."""

    def __call__(
        self,
        individuals: Sequence[Contestant],
        rng: np.random.Generator,
        evo: EvolutionConfig,
        /,
    ) -> int: ...


class Crossover(Protocol):
    """Two children of parents ``a`` and ``b``, ``a``'s child first; the parents stay
    unchanged and the children within ``limits``."""

    def __call__(
        self, a: Genotype, b: Genotype, rng: np.random.Generator, limits: TreeLimits, /
    ) -> tuple[Genotype, Genotype]: ...


class Mutation(Protocol):
    """A mutated copy of ``genotype`` (new subtrees derived with ``grammar``, the
    grammar under test), and the mutation point ``(expression, preorder index)`` or
    None; ``genotype`` stays unchanged."""

    def __call__(
        self, genotype: Genotype, grammar: Grammar, rng: np.random.Generator, limits: TreeLimits, /
    ) -> tuple[Genotype, tuple[str, int] | None]: ...


def tournament_selection(
    fitness: Sequence[float], rng: np.random.Generator, evo: EvolutionConfig, /
) -> int:
    """Tournament selection of ``evo.tournament_size`` (:func:`tournament`)."""
    return tournament(fitness, rng, evo.tournament_size)


#: The built-in operators by kind and name (``crossover: none`` is no crossover); the
#: config checks names against :data:`~snakebot.config.BUILT_IN_OPERATORS`, the same.
BUILT_IN: dict[str, dict[str, Callable[..., Any] | None]] = {
    "initialization": {"ramped": ramped_population, "grammar": grammar_population},
    "selection": {"tournament": tournament_selection, "parsimony": parsimony_tournament},
    "crossover": {"subtree": crossover, "none": None},
    "mutation": {"grammar": mutate_at},
}


#: What checks a built-in's parameters when they are given: the problem, or None.
BUILT_IN_PARAMS: dict[str, Callable[..., str | None]] = {"parsimony": parsimony_problem}


#: Each kind's positional arguments (the Protocols above), for the signature check.
ARGUMENTS: dict[str, tuple[str, ...]] = {
    "initialization": ("grammar", "rng", "n", "limits"),
    "selection": ("fitness", "rng", "evo"),
    "crossover": ("a", "b", "rng", "limits"),
    "mutation": ("genotype", "grammar", "rng", "limits"),
}


def named_operator(kind: str, value: Operator, key: str = "") -> Callable[..., Any] | None:
    """The operator of ``kind`` a config value names, with its parameters: a built-in,
    or the callable of ``package.module:function`` (:func:`load_operator`: imported,
    its signature and parameters checked, and checked at every call)."""
    ((_key, choice),) = operator_choices(value, key or f"evolution.{kind}")
    key = key or f"evolution.{kind}"
    if choice.name not in BUILT_IN[kind]:
        return load_operator(kind, choice.name, key, choice.kwargs)
    built_in = BUILT_IN[kind][choice.name]
    if not choice.params or built_in is None:
        if choice.params:
            raise ConfigError(f"config key '{key}.params': {choice.name} takes no parameters")
        return built_in
    check_params(inspect.signature(built_in), choice.name, key, ARGUMENTS[kind], choice.kwargs)
    if choice.name in BUILT_IN_PARAMS and (
        problem := BUILT_IN_PARAMS[choice.name](**choice.kwargs)
    ):
        raise ConfigError(f"config key '{key}.params': {problem}")
    return functools.wraps(built_in)(functools.partial(built_in, **choice.kwargs))


def named_mutation(value: Mutations, key: str = "evolution.mutation") -> Mutation:
    """The mutation ``evolution.mutation`` names: one operator, or several mixed by
    their rates (:class:`MutationMix`)."""
    choices = operator_choices(value, key)
    if len(choices) == 1:
        return named_operator("mutation", choices[0][1], key)  # type: ignore[return-value]
    return MutationMix(
        tuple(named_operator("mutation", c, k) for k, c in choices),  # type: ignore[misc]
        tuple(c.rate for _k, c in choices),
    )


@dataclass(frozen=True)
class MutationMix:
    """Several mutation operators with rates: each mutation is made by one of them,
    operator i with probability ``rates[i] / sum(rates)``, picked by one draw of the
    ``rng`` passed in (``rng.random()``, before the operator's own draws)."""

    operators: tuple[Mutation, ...]
    rates: tuple[float, ...]

    def __call__(
        self, genotype: Genotype, grammar: Grammar, rng: np.random.Generator, limits: TreeLimits, /
    ) -> tuple[Genotype, tuple[str, int] | None]:
        return self.operators[self.pick(rng)](genotype, grammar, rng, limits)

    def pick(self, rng: np.random.Generator) -> int:
        """The index of the operator to use, from one draw of ``rng``."""
        left = float(rng.random()) * sum(self.rates)
        for i, rate in enumerate(self.rates):
            left -= rate
            if left < 0:
                return i
        return len(self.rates) - 1  # rounding at the top end


def sees_individuals(select: Callable[..., Any]) -> bool:
    """Whether a selection takes the individuals (its first parameter is named
    ``individuals``) rather than the fitnesses."""
    function = getattr(select, "function", select)  # a CheckedOperator's own
    function = getattr(function, "func", function)  # a built-in given parameters
    try:
        first = next(iter(inspect.signature(function).parameters), "")
    except (TypeError, ValueError):
        return False
    return first == "individuals"


# -- a researcher's operator: at the door and at every call --------------------------------
#
# What each kind takes and returns; the judging itself (the form, the code found without
# running it and digested, the signature and parameters once imported, every call) is
# snakebot.code's, shared with the fitness. The commands that make offspring use it;
# nothing else imports an operator.


def load_operator(
    kind: str, value: str, key: str, params: Mapping[str, Any] | None = None
) -> Callable[..., Any]:
    """The operator ``package.module:function`` names, imported, checked to be a Python
    function that takes the arguments of ``kind`` and the keyword ``params``, and
    wrapped so every call passes them and is checked (:class:`CheckedOperator`); a
    one-line ConfigError naming ``key`` if it cannot be had."""
    found = import_operator(value, key)
    check_signature(kind, found, value, key, ARGUMENTS[kind], params)
    return CheckedOperator(kind, found, f"{key} ({value})", _CHECKS[kind], params)


def named_operators(
    evo: EvolutionConfig, initialization_key: str
) -> dict[str, tuple[str, OperatorChoice]]:
    """The operators of ``evo`` that are not built in: config key -> (kind, choice).
    ``initialization_key`` is where its initialization was named (the adaptation's
    own key, ``adaptation.initialization``, for an adaptation's settings)."""
    out = {}
    for kind in BUILT_IN_OPERATORS:
        base = initialization_key if kind == "initialization" else f"evolution.{kind}"
        for key, choice in operator_choices(getattr(evo, kind), base):
            if choice.name not in BUILT_IN_OPERATORS[kind]:
                out[key] = (kind, choice)
    return out


def operator_sources(evo: EvolutionConfig, initialization_key: str) -> list[OperatorSource]:
    """:func:`operator_source` of every operator of ``evo`` that is not built in, with
    the parameters its config gives it."""
    return [
        dataclasses.replace(operator_source(choice.name, key), params=choice.params)
        for key, (_kind, choice) in named_operators(evo, initialization_key).items()
    ]


def check_initialization(result: Any, args: Sequence[Any], label: str) -> list[Genotype]:
    """``n`` genotypes within the limits (args: grammar, rng, n, limits)."""
    grammar, _rng, n, limits = args
    if not isinstance(result, list | tuple):
        raise OperatorError(
            f"{label} returned a {type(result).__name__}, not a list of {n} genotypes"
        )
    if len(result) != n:
        raise OperatorError(f"{label} returned {len(result)} genotypes, not the {n} asked for")
    for i, genotype in enumerate(result):
        check_genotype(genotype, limits, grammar, f"{label} returned, at {i},")
    return list(result)


def check_selection(result: Any, args: Sequence[Any], label: str) -> int:
    """An index into the population (args: fitness, rng, evo): -1 is no index."""
    fitness = args[0]
    if isinstance(result, bool) or not isinstance(result, numbers.Integral):
        raise OperatorError(f"{label} returned a {type(result).__name__}, not an index")
    index = int(result)
    if not 0 <= index < len(fitness):
        raise OperatorError(
            f"{label} returned the index {_short(index)}, not one of 0..{len(fitness) - 1} "
            "(the population)"
        )
    return index


def check_crossover(result: Any, args: Sequence[Any], label: str) -> tuple[Genotype, Genotype]:
    """Two genotypes within the limits (args: a, b, rng, limits)."""
    limits = args[3]
    if not isinstance(result, tuple | list) or len(result) != 2:
        raise OperatorError(f"{label} returned {_what(result)}, not two children")
    for genotype in result:
        check_genotype(genotype, limits, None, f"{label} returned")
    return (result[0], result[1])


def check_mutation(
    result: Any, args: Sequence[Any], label: str
) -> tuple[Genotype, tuple[str, int] | None]:
    """A genotype within the limits and its point, ``(expression, preorder index)`` or
    None (args: genotype, grammar, rng, limits)."""
    _genotype, grammar, _rng, limits = args
    if not isinstance(result, tuple | list) or len(result) != 2:
        raise OperatorError(f"{label} returned {_what(result)}, not (genotype, point)")
    child, point = result
    check_genotype(child, limits, grammar, f"{label} returned")
    if point is not None:
        ok = (
            isinstance(point, tuple | list)
            and len(point) == 2
            and point[0] in ("horizontal", "vertical")
            and isinstance(point[1], numbers.Integral)
            and not isinstance(point[1], bool)
        )
        if ok:
            ok = 0 <= int(point[1]) < len(child.tree(point[0]).nodes())
        if not ok:
            raise OperatorError(
                f"{label} returned the point {_short(point)}, not None or (expression, "
                "preorder index within the new tree)"
            )
        point = (str(point[0]), int(point[1]))
    return child, point


def check_genotype(genotype: Any, limits: TreeLimits, grammar: Any, what: str) -> None:
    """A Genotype whose trees are within ``limits`` (and derivable in ``grammar``'s
    rules, if given)."""
    if not isinstance(genotype, Genotype):
        raise OperatorError(f"{what} a {type(genotype).__name__}, not a Genotype")
    for expression, size, depth in zip(
        ("horizontal", "vertical"), genotype.sizes(), genotype.depths(), strict=True
    ):
        if size > limits.max_size or depth > limits.max_depth:
            raise OperatorError(
                f"{what} a {expression} tree of size {size} and depth {depth}, beyond the "
                f"tree limits (gp.max_size {limits.max_size}, gp.max_depth {limits.max_depth})"
            )
    if grammar is not None:
        try:
            genotype.check(grammar.rules)
        except SnakegpError as exc:
            raise OperatorError(f"{what} a genotype the grammar cannot derive ({exc})") from None


_CHECKS: dict[str, Callable[[Any, Sequence[Any], str], Any]] = {
    "initialization": check_initialization,
    "selection": check_selection,
    "crossover": check_crossover,
    "mutation": check_mutation,
}


def _what(value: Any) -> str:
    if isinstance(value, tuple | list):
        return f"{len(value)} values"
    return f"a {type(value).__name__}"


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


@dataclass(frozen=True)
class Operators:
    """What one run makes and varies genotypes with: the grammar under test, the
    loop's settings, the tree limits and the four operators (today's by default).

    ``crossover`` None makes every offspring a tournament copy, mutated with the
    mutation probability (docs/gp.md). The operators are a run's own value: a run
    whose grammar changes as it goes gets new ``Operators`` between generations.
    """

    grammar: Grammar
    evo: EvolutionConfig
    limits: TreeLimits
    initialize: Initialization = ramped_population
    select: Selection | IndividualSelection = tournament_selection
    crossover: Crossover | None = crossover
    mutate: Mutation = mutate_at

    @classmethod
    def chosen(
        cls,
        grammar: Grammar,
        evo: EvolutionConfig,
        limits: TreeLimits,
        initialization_key: str = "evolution.initialization",
    ) -> Operators:
        """The operators ``evo`` names (``evolution.initialization`` and the rest; a
        researcher's own imported and checked: :func:`load_operator`).
        ``initialization_key`` names where the initialization was given, for errors."""
        keys = {kind: f"evolution.{kind}" for kind in BUILT_IN}
        keys["initialization"] = initialization_key
        load_fitness(evo.fitness)  # measured with the operators' offspring: checked with them
        require_functions(grammar.rules)  # the grammar's own functions, likewise
        return cls(
            grammar,
            evo,
            limits,
            initialize=named_operator("initialization", evo.initialization, keys["initialization"]),  # type: ignore[arg-type]
            select=named_operator("selection", evo.selection, keys["selection"]),  # type: ignore[arg-type]
            crossover=named_operator("crossover", evo.crossover, keys["crossover"]),  # type: ignore[arg-type]
            mutate=named_mutation(evo.mutation, keys["mutation"]),
        )

    @property
    def sees_individuals(self) -> bool:
        """Whether :attr:`select` takes the individuals (:func:`sees_individuals`)."""
        return sees_individuals(self.select)
