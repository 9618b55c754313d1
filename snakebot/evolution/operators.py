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

import hashlib
import importlib
import importlib.machinery
import importlib.util
import inspect
import numbers
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from snakebot.config import BUILT_IN_OPERATORS, EvolutionConfig, TreeLimits
from snakebot.errors import ConfigError, OperatorError, SnakegpError
from snakebot.evolution.selection import tournament
from snakebot.gp import Genotype, crossover, grammar_population, mutate_at, ramped_population
from snakebot.grammar.cfg import Grammar
from snakebot.reading import read_bytes


class Initialization(Protocol):
    """``n`` new genotypes drawn with ``grammar`` within ``limits`` (generation 0)."""

    def __call__(
        self, grammar: Grammar, rng: np.random.Generator, n: int, limits: TreeLimits, /
    ) -> list[Genotype]: ...


class Selection(Protocol):
    """The index of one parent, given the generation's fitnesses in population order
    (``evo`` holds the loop's settings, e.g. ``tournament_size``)."""

    def __call__(
        self, fitness: Sequence[float], rng: np.random.Generator, evo: EvolutionConfig, /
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
    "selection": {"tournament": tournament_selection},
    "crossover": {"subtree": crossover, "none": None},
    "mutation": {"grammar": mutate_at},
}


#: Each kind's positional arguments (the Protocols above), for the signature check.
ARGUMENTS: dict[str, tuple[str, ...]] = {
    "initialization": ("grammar", "rng", "n", "limits"),
    "selection": ("fitness", "rng", "evo"),
    "crossover": ("a", "b", "rng", "limits"),
    "mutation": ("genotype", "grammar", "rng", "limits"),
}


def named_operator(kind: str, name: str, key: str = "") -> Callable[..., Any] | None:
    """The operator of ``kind`` a config value names: a built-in, or the callable of
    ``package.module:function`` (:func:`load_operator`: imported, its signature
    checked, and checked at every call)."""
    if name in BUILT_IN[kind]:
        return BUILT_IN[kind][name]
    return load_operator(kind, name, key or f"evolution.{kind}")


# -- a researcher's operator: at the door and at every call --------------------------------
#
# The one place that judges an operator named in a config: its form (the config), its
# code (found without running it, digested), its signature (once imported), and what
# it returns (every call). The commands that make offspring use it; nothing else
# imports an operator.


def load_operator(kind: str, value: str, key: str) -> Callable[..., Any]:
    """The operator ``package.module:function`` names, imported, checked to be a Python
    function that takes the arguments of ``kind``, and wrapped so every call is
    checked (:class:`CheckedOperator`); a one-line ConfigError naming ``key`` if it
    cannot be had."""
    found = import_operator(value, key)
    check_signature(kind, found, value, key)
    return CheckedOperator(kind, found, f"{key} ({value})")


def import_operator(value: str, key: str) -> Callable[..., Any]:
    """The object ``package.module:function`` names (importing its module: this runs
    the module's code); a one-line ConfigError naming ``key`` if it is malformed,
    cannot be imported or is missing."""
    module_name, attribute = _parts(value, key)
    try:
        found: Any = importlib.import_module(module_name)
    except BaseException as exc:  # noqa: B036 - whatever its code raises, SystemExit too
        # A KeyboardInterrupt raised by the module itself (or Ctrl-C while it runs) is
        # the import's failure, not an interrupted run: nothing was begun yet.
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        if not isinstance(exc, ImportError):
            reason = f"{type(exc).__name__}{': ' + reason if reason else ''} raised by its code"
        reason = reason or type(exc).__name__
        raise ConfigError(
            f"config key '{key}': cannot import module '{module_name}' ({reason})"
        ) from None
    for name in attribute.split("."):
        if not hasattr(found, name):
            raise ConfigError(f"config key '{key}': {module_name} has no attribute '{attribute}'")
        found = getattr(found, name)
    return found  # type: ignore[no-any-return]


def check_signature(kind: str, found: Any, value: str, key: str) -> None:
    """Refuse anything but a Python function (``def``) that takes the positional
    arguments of ``kind``: a builtin such as ``len`` or ``os.system``, a class, a
    generator function or one of another arity is a ConfigError naming ``key``."""
    if not inspect.isfunction(found):
        raise ConfigError(
            f"config key '{key}': {value} is a {type(found).__name__}, not a Python function "
            f"(def NAME({', '.join(ARGUMENTS[kind])}))"
        )
    if inspect.isgeneratorfunction(found) or inspect.iscoroutinefunction(found):
        raise ConfigError(
            f"config key '{key}': {value} is a generator or coroutine function; a {kind} "
            "returns its result"
        )
    arguments = ARGUMENTS[kind]
    try:
        inspect.signature(found).bind(*arguments)
    except TypeError:
        raise ConfigError(
            f"config key '{key}': {value}{inspect.signature(found)} cannot take the "
            f"{len(arguments)} arguments of a {kind} ({', '.join(arguments)})"
        ) from None


def _parts(value: str, key: str) -> tuple[str, str]:
    module_name, _, attribute = value.partition(":")
    names = [*module_name.split("."), *attribute.split(".")]
    if not attribute or not all(n.isidentifier() for n in names):
        raise ConfigError(f"config key '{key}' must be package.module:function, got {value!r}")
    return module_name, attribute


@dataclass(frozen=True)
class OperatorSource:
    """Where a named operator's module is and what it says, found without running it:
    what an experiment records, and what a resume compares."""

    key: str  # the config key (evolution.mutation)
    name: str  # package.module:function
    file: str  # the module's file
    sha256: str  # of the file's bytes
    text: str | None = field(default=None, compare=False)  # its source, if UTF-8 text

    def record(self) -> dict[str, str]:
        return {"name": self.name, "file": self.file, "sha256": self.sha256}


def operator_source(value: str, key: str) -> OperatorSource:
    """The file of the module ``package.module:function`` names and its digest, found as
    the import system would find it but without executing anything (no package's
    ``__init__`` runs); a ConfigError naming ``key`` if it is not there."""
    module_name, _attribute = _parts(value, key)
    loaded = sys.modules.get(module_name)  # imported already (os.path): its file, no code run
    known = getattr(loaded, "__file__", None)
    if isinstance(known, str):
        return _source_of(known, value, key)
    parts = module_name.split(".")
    search: list[str] | None = None
    spec = None
    for i in range(len(parts)):
        name = ".".join(parts[: i + 1])
        spec = importlib.machinery.PathFinder.find_spec(name, search)
        if spec is None and i == 0:  # a built-in or frozen module (no file of its own)
            spec = importlib.util.find_spec(name) if name in _STANDARD else None
        if spec is None:
            raise ConfigError(
                f"config key '{key}': cannot import module '{module_name}' (no module named "
                f"'{name}')"
            )
        search = list(spec.submodule_search_locations or [])
    assert spec is not None
    origin = spec.origin if spec.has_location else None
    if not origin:
        raise ConfigError(
            f"config key '{key}': module '{module_name}' has no source file (built into "
            "Python): an operator is a Python function in a module of your own"
        )
    return _source_of(origin, value, key)


def _source_of(origin: str, value: str, key: str) -> OperatorSource:
    raw = read_bytes(origin, "operator module", ConfigError, kind="operator")
    try:
        text: str | None = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = None
    return OperatorSource(key, value, origin, hashlib.sha256(raw).hexdigest(), text)


#: Modules without a file of their own that find_spec may look up (it imports nothing).
_STANDARD = frozenset({"builtins", "sys", "_io", "marshal", "posix", "time", "itertools"})


def named_operators(evo: EvolutionConfig, initialization_key: str) -> dict[str, tuple[str, str]]:
    """The operators of ``evo`` that are not built in: config key -> (kind, name).
    ``initialization_key`` is where its initialization was named (the adaptation's
    own key, ``adaptation.initialization``, for an adaptation's settings)."""
    out = {}
    for kind in BUILT_IN_OPERATORS:
        value = getattr(evo, kind)
        if value not in BUILT_IN[kind]:
            key = initialization_key if kind == "initialization" else f"evolution.{kind}"
            out[key] = (kind, value)
    return out


def operator_sources(evo: EvolutionConfig, initialization_key: str) -> list[OperatorSource]:
    """:func:`operator_source` of every operator of ``evo`` that is not built in."""
    return [
        operator_source(value, key)
        for key, (_kind, value) in named_operators(evo, initialization_key).items()
    ]


class CheckedOperator:
    """A researcher's operator, checked at every call: what it raises and what it
    returns of the wrong count, type, range or size is an :class:`OperatorError`
    naming it (``label``: its config key and name), not a traceback or a silently
    wrong population."""

    def __init__(self, kind: str, function: Callable[..., Any], label: str) -> None:
        self.kind, self.function, self.label = kind, function, label
        self._check = _CHECKS[kind]

    def __call__(self, *args: Any) -> Any:
        try:
            result = self.function(*args)
        except SnakegpError:
            raise
        except Exception as exc:  # a researcher's bug: one line naming the operator
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            raise OperatorError(
                f"{self.label} raised {type(exc).__name__}{': ' + reason if reason else ''}"
            ) from None
        return self._check(result, args, self.label)

    def __repr__(self) -> str:
        return f"CheckedOperator({self.kind}, {self.label})"


def check_initialization(result: Any, args: Sequence[Any], label: str) -> list[Genotype]:
    """``n`` genotypes within the limits (args: grammar, rng, n, limits)."""
    grammar, _rng, n, limits = args
    if not isinstance(result, list | tuple):
        raise OperatorError(f"{label} returned a {type(result).__name__}, not a list of {n} "
                            "genotypes")  # fmt: skip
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
            isinstance(point, tuple | list) and len(point) == 2
            and point[0] in ("horizontal", "vertical")
            and isinstance(point[1], numbers.Integral) and not isinstance(point[1], bool)
        )  # fmt: skip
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
    select: Selection = tournament_selection
    crossover: Crossover | None = crossover
    mutate: Mutation = mutate_at

    @classmethod
    def chosen(
        cls, grammar: Grammar, evo: EvolutionConfig, limits: TreeLimits,
        initialization_key: str = "evolution.initialization",
    ) -> Operators:  # fmt: skip
        """The operators ``evo`` names (``evolution.initialization`` and the rest; a
        researcher's own imported and checked: :func:`load_operator`).
        ``initialization_key`` names where the initialization was given, for errors."""
        keys = {kind: f"evolution.{kind}" for kind in BUILT_IN}
        keys["initialization"] = initialization_key
        return cls(
            grammar, evo, limits,
            initialize=named_operator("initialization", evo.initialization, keys["initialization"]),  # type: ignore[arg-type]
            select=named_operator("selection", evo.selection, keys["selection"]),  # type: ignore[arg-type]
            crossover=named_operator("crossover", evo.crossover, keys["crossover"]),  # type: ignore[arg-type]
            mutate=named_operator("mutation", evo.mutation, keys["mutation"]),  # type: ignore[arg-type]
        )  # fmt: skip
