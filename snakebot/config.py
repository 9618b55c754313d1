"""Typed, validated experiment configs, loaded from and written to YAML.

A config is a tree of frozen dataclasses. :func:`from_mapping` checks every key
and type once, at the door, and raises :class:`~snakebot.errors.ConfigError`
naming the offending key (``physics.substeps``); after that the code trusts it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import reprlib
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin

import yaml

from snakebot.errors import ConfigError
from snakebot.migrations import CONFIG_VERSION, CONFIG_VERSIONS, UNVERSIONED_CONFIG
from snakebot.reading import LIMITS, read_text

T = TypeVar("T")


@dataclass(frozen=True)
class PhysicsConfig:
    """The body, the contacts and the numerics of a trial (docs/physics.md).

    Defaults: the paper's Snakebot (15 spheres of 5 cm, 0.1 kg, joints of +-pi/4),
    and the numerics chosen by the fidelity study in docs/physics.md.
    """

    segments: int = 15
    radius: float = 0.05
    mass: float = 0.1
    angle_limit: float = math.pi / 4
    servo_gain: float = 10.0
    max_torque: float = 1.0
    friction_mu: float = 1.0
    rolling_friction: float = 0.01
    rolling_model: Literal["rows", "torque", "none"] = "torque"
    # "slip": each contact's first friction direction along its tangential slip, so
    # sliding friction is isotropic; "axes": ODE's fixed axes (docs/physics.md). Slip
    # chosen by the confirmation study: under it QuickStep's champions hold at the
    # reference, under the axes they did not.
    friction_directions: Literal["axes", "slip"] = "slip"
    contact_erp: float = 0.2
    contact_cfm: float = 1e-4
    self_collision: bool = True
    # Readings of the paper where it is silent (docs/fidelity.md). What a damaged joint
    # does: "limp" (no motor, stops hold), "held" (its servo holds it at 0) or "locked"
    # (rigid at 0).
    damage_mode: Literal["limp", "held", "locked"] = "limp"
    # The unit of the programs' variable `time`: "step" (the control step index 0..179)
    # or "second" (k x control_dt). Applied to the programs, not in the core.
    time_unit: Literal["step", "second"] = "step"
    # How a desired angle beyond the stops is brought within them: "clamp" to
    # [-limit, limit], or "tanh", limit x tanh(x / limit) (smooth, near x for small x).
    angle_saturation: Literal["clamp", "tanh"] = "clamp"
    gravity: float = 9.81
    erp: float = 0.2
    cfm: float = 1e-5
    # Chosen by the confirmation study (docs/physics.md): QuickStep at 1.25 ms, a third
    # of dWorldStep's cost; the reference every champion is checked at stays
    # dWorldStep at 1.25 ms (snakebot.fidelity.reference_fidelity).
    solver: Literal["step", "quickstep"] = "quickstep"
    substeps: int = 40
    iterations: int = 20  # QuickStep only
    ode_seed: int = 0
    step_memory_reserve: int = 65536  # bytes; ODE's own default
    initial_heading: float = 0.0  # rad; the body starts straight along this heading
    control_steps: int = 180
    control_dt: float = 0.05
    max_speed: float = 50.0
    max_joint_gap: float = 0.025

    @property
    def joints(self) -> int:
        return self.segments - 1

    @property
    def body_length(self) -> float:
        return 2.0 * self.radius * self.segments

    def validate(self, where: str = "physics") -> None:
        """The core's own checks (cpp/snakebot_sim.cpp, check_params), at the door."""
        positive = ["radius", "mass", "angle_limit", "control_dt", "max_speed", "max_joint_gap"]
        for name in positive:
            _require(getattr(self, name) > 0, f"{where}.{name}", "must be > 0")
        non_negative = [
            "servo_gain", "max_torque", "friction_mu", "rolling_friction", "contact_cfm", "cfm",
        ]  # fmt: skip
        for name in non_negative:
            _require(getattr(self, name) >= 0, f"{where}.{name}", "must be >= 0")
        for name in ["erp", "contact_erp"]:
            _require(0 <= getattr(self, name) <= 1, f"{where}.{name}", "must be in [0, 1]")
        _require(2 <= self.segments <= 200, f"{where}.segments", "must be in 2..200")
        _require(self.angle_limit < 1.5, f"{where}.angle_limit", "must be < 1.5 rad")
        _require(1 <= self.substeps <= 1000, f"{where}.substeps", "must be in 1..1000")
        _require(1 <= self.iterations <= 10000, f"{where}.iterations", "must be in 1..10000")
        _require(
            1 <= self.control_steps <= 100000, f"{where}.control_steps", "must be in 1..100000"
        )
        _require(self.control_dt <= 10, f"{where}.control_dt", "must be in (0, 10] s")
        _require(0 <= self.ode_seed < 2**64, f"{where}.ode_seed", "must be in 0..2^64-1")
        _require(
            0 <= self.step_memory_reserve <= 2**30,
            f"{where}.step_memory_reserve",
            "must be in 0..2^30 bytes",
        )
        _require(
            abs(self.initial_heading) <= 100,
            f"{where}.initial_heading",
            "must be in [-100, 100] rad",
        )


#: The deepest tree a genotype file may hold (the S-expression and XML readers refuse
#: deeper nesting, and tree limits stay below it): every recursive walk of a tree
#: stays far from Python's recursion limit.
MAX_TREE_DEPTH = 200


@dataclass(frozen=True)
class TreeLimits:
    """Limits that hold for every expression tree after every operator (config ``gp``).

    ``size`` is the number of symbols of the prefix S-expression (functions,
    variables and constants); ``depth`` is the depth of that expression tree, a
    lone terminal having depth 1 (docs/gp.md). Initial trees have depths in
    ``init_min_depth..init_max_depth`` (ramped half-and-half). The defaults leave
    room for the reference gait (horizontal: size 16, depth 8).
    """

    max_depth: int = 8
    max_size: int = 60
    init_min_depth: int = 2
    init_max_depth: int = 6

    def __post_init__(self) -> None:
        self._check_shape("gp")

    def fits(self, tree: Any) -> bool:
        """Whether a tree (anything with ``size`` and ``depth``) is within the limits."""
        return bool(tree.size <= self.max_size and tree.depth <= self.max_depth)

    def validate(self, where: str = "gp") -> None:
        """The shape checks of construction, and that the limits suit each other."""
        self._check_shape(where)
        # A tree of depth d has at least d symbols (a chain of one-argument functions).
        _require(
            self.max_size >= self.init_max_depth,
            f"{where}.max_size",
            f"({self.max_size}) must be >= init_max_depth ({self.init_max_depth}): a tree of "
            "depth d has at least d symbols",
        )

    def _check_shape(self, where: str) -> None:
        # The generator itself copes with any of these (a single terminal at worst).
        deepest = MAX_TREE_DEPTH
        for name, high in (("max_depth", deepest), ("max_size", 100_000),
                           ("init_min_depth", deepest), ("init_max_depth", deepest)):  # fmt: skip
            value = getattr(self, name)
            _require(
                not isinstance(value, bool) and isinstance(value, int) and 1 <= value <= high,
                f"{where}.{name}",
                f"must be an integer in 1..{high}, got {_show(value)}",
            )
        _require(
            self.init_min_depth <= self.init_max_depth,
            f"{where}.init_min_depth",
            f"({self.init_min_depth}) must be <= init_max_depth ({self.init_max_depth})",
        )
        _require(
            self.init_max_depth <= self.max_depth,
            f"{where}.init_max_depth",
            f"({self.init_max_depth}) must be <= max_depth ({self.max_depth})",
        )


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
        return dict(self.params)

    def as_data(self, with_rate: bool = False) -> dict[str, Any]:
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


@dataclass(frozen=True)
class EvolutionConfig:
    """The generation loop (paper Table 1; readings in docs/fidelity.md)."""

    population: int = 200
    tournament_size: int = 2
    elitism: int = 4
    reproduction_ratio: float = 0.1
    mutation_probability: float = 0.01
    target_fitness: float = 100.0
    max_generations: int = 30
    stagnation_generations: int = 16
    # The operators, by name (docs/extending.md): a built-in one (BUILT_IN_OPERATORS)
    # or a researcher's own, package.module:function, each with parameters if given
    # as {name: ..., params: {...}}; several mutations as a list with rates.
    initialization: Operator = "ramped"  # generation 0 after the seed genotypes
    selection: Operator = "tournament"
    crossover: Operator = "subtree"  # none: every offspring a tournament copy
    mutation: Mutations = "grammar"
    # What a trial's fitness is: "distance" (the paper's: 100 x displacement / two body
    # lengths, computed by the core) or a function of the trial's measures
    # (snakebot.measures; built in: velocity_along).
    fitness: Operator = "distance"

    def validate(self, where: str = "evolution") -> None:
        _require(
            2 <= self.population <= MAX_POPULATION,
            f"{where}.population",
            f"must be in 2..{MAX_POPULATION}",
        )
        _require(
            1 <= self.tournament_size <= self.population,
            f"{where}.tournament_size",
            "must be in 1..population",
        )
        _require(
            0 <= self.elitism < self.population, f"{where}.elitism", "must be in 0..population-1"
        )
        _require(
            0 <= self.reproduction_ratio <= 1, f"{where}.reproduction_ratio", "must be in [0, 1]"
        )
        _require(
            0 <= self.mutation_probability <= 1,
            f"{where}.mutation_probability",
            "must be in [0, 1]",
        )
        _require(
            0 <= self.max_generations <= MAX_GENERATIONS,
            f"{where}.max_generations",
            f"must be in 0..{MAX_GENERATIONS}",
        )
        _require(
            1 <= self.stagnation_generations <= MAX_GENERATIONS,
            f"{where}.stagnation_generations",
            f"must be in 1..{MAX_GENERATIONS}",
        )
        for kind in BUILT_IN_OPERATORS:
            for key, choice in operator_choices(getattr(self, kind), f"{where}.{kind}"):
                check_operator(kind, choice.name, key)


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
    module_name, _, attribute = value.partition(":") if isinstance(value, str) else ("", "", "")
    names = [*module_name.split("."), *attribute.split(".")]
    if not attribute or not all(n.isidentifier() for n in names):
        choices = ", ".join(BUILT_IN_OPERATORS.get(kind, ()))
        raise ConfigError(
            f"config key '{key}' must be a built-in {kind} ({choices}) or "
            f"package.module:function, got {_show(value)}"
        )


#: What a symbol of one's own may look like: a word the BNF reader takes as one terminal.
_FUNCTION_SYMBOL = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,39}$")
#: The phenotype's own functions and variables (snakebot.gp.phenotype): not renamed.
RESERVED_SYMBOLS = frozenset({"sin", "cos", "nop", "sqr", "sqrt", "time", "segment_id", "ADF"})


def _function_bindings(value: Any, key: str) -> FunctionBindings:
    """``grammar_functions``' YAML mapping (symbol -> operator value) as sorted pairs."""
    if not isinstance(value, Mapping):
        raise ConfigError(
            f"config key '{key}' must be a mapping of symbol: package.module:function, "
            f"got {_show(value)}"
        )
    pairs = []
    for symbol, given in value.items():
        if not isinstance(symbol, str):
            raise ConfigError(f"config key '{key}' has {_show(symbol)}, not a symbol")
        pairs.append((symbol, _operator(given, f"{key}.{symbol}", several=False)))
    return tuple(sorted(pairs))


def check_function_bindings(bindings: FunctionBindings, key: str = "grammar_functions") -> None:
    """Refuse a symbol that is not a plain word or names one of the phenotype's own, or
    a function not of the form package.module:function (form only: nothing imported)."""
    for symbol, choice in bindings:
        where = f"{key}.{symbol}"
        _require(
            bool(_FUNCTION_SYMBOL.match(symbol)), where,
            "must be a word of letters, digits and _ (at most 40) to be a grammar symbol",
        )  # fmt: skip
        _require(
            symbol not in RESERVED_SYMBOLS, where,
            "names one of the phenotype's own functions or variables; choose another symbol",
        )  # fmt: skip
        name = choice.name if isinstance(choice, OperatorChoice) else choice
        module_name, _, attribute = name.partition(":")
        parts_ = [*module_name.split("."), *attribute.split(".")]
        _require(
            bool(attribute) and all(p.isidentifier() for p in parts_), where,
            f"must be package.module:function, got {_show(name)}",
        )  # fmt: skip


def _operator(value: Any, key: str, several: bool) -> Any:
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
    raise ConfigError(f"config key '{key}' must be {form}, got {_show(value)}")


def _choice(value: Any, key: str, rated: bool) -> OperatorChoice:
    if isinstance(value, str) and rated:
        return OperatorChoice(value)
    if not isinstance(value, Mapping):
        raise ConfigError(
            f"config key '{key}' must be {{name: ..., params: {{...}}}}, got {_show(value)}"
        )
    known = ("name", "params", "rate") if rated else ("name", "params")
    unknown = sorted(str(k) for k in set(value) - set(known))
    if unknown:
        raise ConfigError(f"unknown config key '{key}.{unknown[0]}' (known keys: "
                          f"{', '.join(known)})")  # fmt: skip
    name = value.get("name")
    if not isinstance(name, str):
        raise ConfigError(f"config key '{key}.name' must be a string, got {_show(name)}")
    params = value.get("params", {})
    if not isinstance(params, Mapping):
        raise ConfigError(f"config key '{key}.params' must be a mapping, got {_show(params)}")
    pairs = []
    for param, given in params.items():
        if not isinstance(param, str) or not param.isidentifier():
            raise ConfigError(f"config key '{key}.params' has {_show(param)}, not a keyword "
                              "name")  # fmt: skip
        pairs.append((param, _param(given, f"{key}.params.{param}")))
    rate = value.get("rate", 1.0)
    if rated:
        rate = _convert(rate, float, f"{key}.rate")
        _require(0 < rate <= 1e9, f"{key}.rate", f"must be > 0, got {_show(rate)}")
    return OperatorChoice(name, tuple(sorted(pairs)), rate)


def _param(value: Any, key: str) -> Any:
    """A parameter's value: a YAML scalar or a list of them (kept as a tuple, so a
    config stays hashable); numbers finite."""
    if isinstance(value, list | tuple):
        return tuple(_param(v, f"{key}[{i}]") for i, v in enumerate(value))
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"config key '{key}' must be finite, got {_show(value)}")
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise ConfigError(f"config key '{key}' must be a number, string, true/false or a list "
                      f"of them, got {_show(value)}")  # fmt: skip


def _plain_param(value: Any) -> Any:
    return [_plain_param(v) for v in value] if isinstance(value, tuple) else value


#: The heading step of chaos samples, in degrees: 1e-9 rad, a rounding error of the
#: start pose, after which the trials differ only as chaos makes them.
CHAOS_STEP_DEG = math.degrees(1e-9)


@dataclass(frozen=True)
class FidelityConfig:
    """How a fitness is measured from trials (docs/physics.md, "Fidelity").

    ``trials`` > 1 measures every fitness as the ``aggregate`` of that many
    trials, trial j starting with the body turned by j x ``heading_step_deg``
    (evaluation noise in Jakobi's sense: an exact symmetry of the ideal
    physics, so any difference is numerical or a friction-pyramid artefact).
    ``screen_substeps`` > 0 turns on multi-fidelity evaluation: every new
    individual is screened by one trial with that many substeps (and the
    screen's rolling model and solver); the individuals that would become an
    elite or the best of a generation are then measured at full fidelity
    (``physics`` and ``trials``), which is their fitness from then on.
    """

    # Chosen by the fidelity and confirmation studies (docs/physics.md): new individuals
    # are screened by one QuickStep trial at 10 ms; the top of each generation is
    # measured at full fidelity, four chaos samples (trial j turned by j x 1e-9 rad:
    # the same gait, started a rounding error apart, as chaos makes it vary).
    trials: int = 4
    heading_step_deg: float = CHAOS_STEP_DEG
    aggregate: Literal["mean", "min"] = "mean"
    screen_substeps: int = 5  # 0: no screening, every fitness at full fidelity
    screen_rolling_model: Literal["same", "rows", "torque", "none"] = "same"
    screen_solver: Literal["same", "step", "quickstep"] = "quickstep"
    # Racing confirmation (docs/physics.md, "Racing"; with screening only, since it
    # races the confirmations of screened individuals): a confirmation's trials are
    # measured one at a time, and an individual stops once its mean so far, plus
    # racing_z standard errors of what its remaining trials can add (per-trial spread
    # racing_spread x the threshold), stays below the fitness it must beat.
    # Chosen by the confirmation study (docs/physics.md): racing on, with the per-trial
    # spread of the chaos samples measured on real genotypes (the chaos floor's median).
    racing: bool = True
    racing_spread: float = 0.2  # per-trial std / mean of a confirmation's trials
    racing_z: float = 2.0
    # What a best crossing evolution.target_fitness must hold at before a run stops:
    # "reference" measures it again at the reference (dWorldStep 1.25 ms, 4 headings;
    # snakebot.fidelity.reference_fidelity), which is its fitness from then on, and the
    # run goes on unless it is still above the target there; "full" stops on the full
    # fidelity alone (config versions 1-4). With "reference" every best-of-run is also
    # measured at the reference, and its run's result records it.
    stop_confirmation: Literal["full", "reference"] = "reference"

    @property
    def screening(self) -> bool:
        return self.screen_substeps > 0

    def validate(self, where: str = "fidelity") -> None:
        _require(1 <= self.trials <= 64, f"{where}.trials", "must be in 1..64")
        _require(
            0 <= self.heading_step_deg <= 360, f"{where}.heading_step_deg", "must be in [0, 360]"
        )
        _require(
            0 <= self.screen_substeps <= 1000, f"{where}.screen_substeps", "must be in 0..1000"
        )
        _require(0 < self.racing_spread <= 10, f"{where}.racing_spread", "must be in (0, 10]")
        _require(0 < self.racing_z <= 10, f"{where}.racing_z", "must be in (0, 10]")


#: An arm of the adaptation sweep: the grammar its runs vary with. G and G* are the
#: paper's; G*+ is G* learned online (beyond the paper, docs/replication.md).
Arm = Literal["G", "G*", "G*+"]
#: Every arm, in the order a sweep runs and reports them.
ARMS: tuple[Arm, ...] = get_args(Arm)


@dataclass(frozen=True)
class AdaptationConfig:
    """Adaptation to damage (paper §3.3); everything else as in ``evolution``.

    ``initialization`` fills generation 0 after the seed champions: ``grammar``
    draws every individual from the grammar under test (the paper's "190 applying
    the probabilistic context sensitive grammar"), ``ramped`` is ramped
    half-and-half with it (docs/gp.md); it is the adaptation's
    ``evolution.initialization``, so any initialization operator may be named.
    Two departures from the paper, for the contrasts that isolate the grammar
    (docs/replication.md): ``seed_champions`` False starts from the grammar alone
    (no healthy best-of-run genotypes); ``crossover`` False makes every offspring
    a mutated tournament copy (the adaptation's ``evolution.crossover: none``; with
    ``mutation_probability: 1``: mutation only). ``arms`` are the grammars compared
    (:data:`ARMS`); the G*+ arm's table learns online with ``online_programs`` and
    ``online_rate`` (:mod:`snakebot.grammar.online`).
    """

    damage_levels: tuple[int, ...] = (1, 2, 4, 8)
    runs: int = 20  # per (damage level, grammar)
    # Run indices first_run .. first_run + runs - 1 (each with the seed of run k of a
    # sweep of that level): fresh runs that share nothing with runs 0..first_run-1.
    first_run: int = 0
    population: int = 0  # 0: evolution.population
    mutation_probability: float = 0.1
    max_generations: int = 30
    stop_early: bool = False  # run the full max_generations, so the curves are comparable
    initialization: Operator = "grammar"  # an initialization operator (evolution.initialization)
    seed_champions: bool = True  # False: a departure from the paper (contrast a)
    crossover: bool = True  # False: a departure from the paper (contrast b)
    # The grammars compared, each an arm of runs with the same seeds: the paper's G and
    # G*, and G*+ (G* learned online, beyond the paper; docs/replication.md).
    arms: tuple[Arm, ...] = ("G", "G*")
    # G*+: after every generation its table moves toward the distribution of the
    # generation's online_programs fittest distinct programs by online_rate (PGE's
    # learning factor and its single best individual; docs/gp.md).
    online_programs: int = 1
    online_rate: float = 0.01

    def validate(self, where: str = "adaptation") -> None:
        check_operator("initialization", operator_name(self.initialization),
                       f"{where}.initialization")  # fmt: skip
        _require(len(self.damage_levels) > 0, f"{where}.damage_levels", "must not be empty")
        for level in self.damage_levels:
            _require(level >= 0, f"{where}.damage_levels", "must hold counts >= 0")
        _require(1 <= self.runs <= MAX_RUNS, f"{where}.runs", f"must be in 1..{MAX_RUNS}")
        _require(
            0 <= self.first_run <= MAX_RUN_NUMBER,
            f"{where}.first_run",
            f"must be in 0..{MAX_RUN_NUMBER}",
        )
        _require(
            self.population == 0 or 2 <= self.population <= MAX_POPULATION,
            f"{where}.population",
            f"must be 0 (evolution.population) or in 2..{MAX_POPULATION}",
        )
        _require(
            0 <= self.mutation_probability <= 1,
            f"{where}.mutation_probability",
            "must be in [0, 1]",
        )
        _require(
            0 <= self.max_generations <= MAX_GENERATIONS,
            f"{where}.max_generations",
            f"must be in 0..{MAX_GENERATIONS}",
        )
        _require(len(self.arms) > 0, f"{where}.arms", "must name at least one grammar")
        _require(
            len(set(self.arms)) == len(self.arms), f"{where}.arms", "must not name a grammar twice"
        )
        _require(
            1 <= self.online_programs <= MAX_POPULATION,
            f"{where}.online_programs",
            f"must be in 1..{MAX_POPULATION}",
        )
        _require(0 <= self.online_rate <= 1, f"{where}.online_rate", "must be in [0, 1]")


@dataclass(frozen=True)
class ExperimentConfig:
    """One experiment: how many runs, seeded how, evaluated where, and with what."""

    config_version: int = CONFIG_VERSION  # what the keys a config omits mean
    name: str = "experiment"
    purpose: Literal["results", "test"] = "results"  # "test": every report says so
    seed: int = 0
    runs: int = 10
    first_run: int = 0  # runs are first_run .. first_run + runs - 1: run k alone = run k of a sweep
    workers: int = 0  # 0: one worker process per core
    batch_size: int = 8  # at most this many trials per task sent to a worker
    parallel_runs: int = 0  # runs evolved side by side; 0: one more than the workers
    # The BNF file of the grammar G (docs/gp.md, "Grammar files"); "": the paper's Fig. 4,
    # the packaged snakebot.bnf. Relative to the config file that names it.
    grammar_file: str = ""
    # Functions of one's own that the grammar file uses (docs/extending.md): symbol ->
    # package.module:function (or {name, params}); imported only to evaluate programs.
    grammar_functions: FunctionBindings = ()
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    gp: TreeLimits = field(default_factory=TreeLimits)
    evolution: EvolutionConfig = field(default_factory=EvolutionConfig)
    adaptation: AdaptationConfig = field(default_factory=AdaptationConfig)
    fidelity: FidelityConfig = field(default_factory=FidelityConfig)

    def validate(self) -> None:
        _require(
            not isinstance(self.config_version, bool)
            and self.config_version in range(1, CONFIG_VERSION + 1),
            "config_version",
            f"must be in 1..{CONFIG_VERSION} (this snakegp's), got {self.config_version}",
        )
        _require(1 <= self.runs <= MAX_RUNS, "runs", f"must be in 1..{MAX_RUNS}")
        _require(0 <= self.seed < 2**128, "seed", "must be in 0..2^128-1")
        _require(
            0 <= self.first_run <= MAX_RUN_NUMBER, "first_run", f"must be in 0..{MAX_RUN_NUMBER}"
        )
        _require(0 <= self.workers <= 4096, "workers", "must be in 0..4096 (0 = one per core)")
        _require(1 <= self.batch_size <= 100_000, "batch_size", "must be in 1..100000")
        _require(
            0 <= self.parallel_runs <= 4096, "parallel_runs", "must be in 0..4096 (0 = workers + 1)"
        )
        check_function_bindings(self.grammar_functions)
        self.physics.validate()
        self.gp.validate()
        self.evolution.validate()
        self.adaptation.validate()
        self.fidelity.validate()
        _require(
            self.adaptation.population == 0 or self.evolution.elitism < self.adaptation.population,
            "adaptation.population",
            "must be larger than evolution.elitism",
        )
        population = self.adaptation.population or self.evolution.population
        _require(
            self.adaptation.online_programs <= population,
            "adaptation.online_programs",
            f"must be at most the adaptation's population ({population})",
        )
        levels = self.adaptation.damage_levels
        _require(
            all(level <= self.physics.joints for level in levels),
            "adaptation.damage_levels",
            f"must hold counts in 0..{self.physics.joints} (the segments with a joint): "
            f"physics.segments is {self.physics.segments}, too short for damage level "
            f"{max(levels)}; give adaptation.damage_levels for this body too",
        )
        _require(
            len(set(levels)) == len(levels),
            "adaptation.damage_levels",
            "must not name a damage level twice",
        )


MAX_RUNS = 100_000
MAX_RUN_NUMBER = 10**9
MAX_POPULATION = 1_000_000
MAX_GENERATIONS = 100_000


def _require(ok: bool, key: str, message: str) -> None:
    if not ok:
        raise ConfigError(f"config key '{key}' {message}")


def _convert(value: Any, annotation: Any, key: str) -> Any:
    """Check one YAML value against a field's annotation; ints are accepted as floats."""
    if annotation == FunctionBindings:
        return _function_bindings(value, key)
    origin = get_origin(annotation)
    if origin in (typing.Union, types.UnionType) and OperatorChoice in get_args(annotation):
        several = any(get_origin(a) is tuple for a in get_args(annotation))
        return _operator(value, key, several)
    if dataclasses.is_dataclass(annotation):
        if not isinstance(value, Mapping):
            raise ConfigError(f"config key '{key}' must be a mapping, got {_show(value)}")
        return from_mapping(annotation, value, prefix=f"{key}.")  # type: ignore[arg-type]
    if origin is Literal:
        choices = get_args(annotation)
        if value not in choices:
            raise ConfigError(
                f"config key '{key}' must be one of {list(choices)}, got {_show(value)}"
            )
        return value
    if origin in (typing.Union, types.UnionType):
        options = get_args(annotation)
        if value is None and type(None) in options:
            return None
        inner = [o for o in options if o is not type(None)]
        return _convert(value, inner[0], key)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"config key '{key}' must be a list, got {_show(value)}")
        (item_type, _ellipsis) = get_args(annotation)
        return tuple(_convert(v, item_type, f"{key}[{i}]") for i, v in enumerate(value))
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"config key '{key}' must be true or false, got {_show(value)}")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"config key '{key}' must be an integer, got {_show(value)}")
        return value
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"config key '{key}' must be a number, got {_show(value)}")
        if not math.isfinite(value):
            raise ConfigError(f"config key '{key}' must be finite, got {_show(value)}")
        return float(value)
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(f"config key '{key}' must be a string, got {_show(value)}")
        return value
    raise TypeError(f"unsupported annotation {annotation!r} for {key}")  # a bug, not user error


def from_mapping(cls: type[T], data: Mapping[str, Any], prefix: str = "") -> T:
    """Build dataclass ``cls`` from a mapping, rejecting unknown keys and wrong types."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(
            f"unknown config key '{prefix}{unknown[0]}' (known keys: {', '.join(fields)})"
        )
    values = {name: _convert(value, hints[name], f"{prefix}{name}") for name, value in data.items()}
    return cls(**values)


def to_mapping(config: Any) -> dict[str, Any]:
    """The plain-data form of a config (what is written as YAML)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if f.name == "grammar_functions":
            out[f.name] = {symbol: v.as_data() if isinstance(v, OperatorChoice) else v
                           for symbol, v in value}  # fmt: skip
        elif isinstance(value, OperatorChoice):
            out[f.name] = value.as_data()
        elif dataclasses.is_dataclass(value):
            out[f.name] = to_mapping(value)
        elif isinstance(value, tuple):
            out[f.name] = [v.as_data(True) if isinstance(v, OperatorChoice) else v
                           for v in value]  # fmt: skip
        else:
            out[f.name] = value
    return out


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, stricter: duplicate keys and alias floods are errors, and
    ``1e9`` is a number (YAML 1.1 wants ``1.0e9``)."""

    MAX_ALIASES = 100

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.aliases = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self.aliases += 1
            if self.aliases > self.MAX_ALIASES:
                raise ConfigError(f"uses more than {self.MAX_ALIASES} YAML aliases (*name)")
        return super().compose_node(parent, index)

    def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _value_node in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, str | int | float | bool | None):  # `? [a, b]: ...`
                raise ConfigError(
                    f"has a key that is a {type(key).__name__}, not a name "
                    f"(line {key_node.start_mark.line + 1})"
                )
            if key in seen:
                raise ConfigError(
                    f"has the key {_show(key)} twice (line {key_node.start_mark.line + 1})"
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


#: The most digits of an integer a config may hold (2^128 has 39): Python refuses to
#: convert more than 4300, and a number that long is a mistake anyway.
MAX_DIGITS = 100


def _construct_int(loader: _StrictLoader, node: Any) -> int:
    digits = sum(c.isdigit() for c in str(node.value))
    if digits > MAX_DIGITS:  # counted before int() is asked to convert it
        raise ConfigError(
            f"has an integer of {digits} digits (line {node.start_mark.line + 1}); at most "
            f"{MAX_DIGITS}"
        )
    return loader.construct_yaml_int(node)  # type: ignore[no-any-return]


_StrictLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)  # type: ignore[arg-type]
_StrictLoader.add_constructor(
    "tag:yaml.org,2002:map",
    lambda loader, node: loader.construct_mapping(node, deep=True),  # type: ignore[arg-type]
)
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping, turning every failure into a ConfigError naming the file."""
    path = Path(path)
    text = read_text(path, "config", ConfigError)  # a regular file, at most 1 MiB
    try:
        data = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a safe loader
    except ConfigError as exc:
        raise ConfigError(f"config file {path} {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"config file {path} is not valid YAML{where}") from None
    except RecursionError:
        raise ConfigError(f"config file {path} is nested too deeply") from None
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"config file {path} must hold a mapping of keys, not {type(data).__name__}"
        )
    return dict(data)


def parse_setting(item: str) -> tuple[list[str], Any]:
    """``section.key=value`` (``--set``) as its key path and value; the value is read as
    YAML (``50``, ``true``, ``[1, 2]``, ``step``), so it is checked exactly like the same
    value in a file (:func:`from_mapping`)."""
    key, eq, text = item.partition("=")
    names = [n.strip() for n in key.split(".")]
    if not eq or not all(names):
        raise ConfigError(
            f"--set {_show(item)}: expected SECTION.KEY=VALUE, e.g. evolution.population=50"
        )
    key = ".".join(names)
    if not text.strip():
        raise ConfigError(f"--set {key}: no value after '='")
    try:
        value = yaml.load(text, Loader=_StrictLoader)  # noqa: S506
    except ConfigError as exc:  # e.g. an integer of 5000 digits
        raise ConfigError(f"--set {key}: the value {exc}") from None
    except (yaml.YAMLError, RecursionError):
        raise ConfigError(f"--set {key}: {_show(text)} is not a YAML value") from None
    if value is None:
        raise ConfigError(
            f"--set {key}: {text.strip()[:20]} is no value; give one (or leave --set {key} "
            "out for the config's own)"
        )
    return names, value


def settings(items: Sequence[str]) -> dict[str, Any]:
    """The nested mapping of ``--set`` items (what a YAML file with those keys gives);
    a key given twice, or as a section and a value, is an error."""
    out: dict[str, Any] = {}
    for item in items:
        names, value = parse_setting(item)
        node = out
        for i, name in enumerate(names[:-1]):
            node = node.setdefault(name, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {'.'.join(names)}: {'.'.join(names[: i + 1])} is set "
                                  "to a value too")  # fmt: skip
        if names[-1] in node:
            raise ConfigError(f"--set {'.'.join(names)} is given twice")
        node[names[-1]] = value
    return out


def with_settings(extra: Mapping[str, Any], sets: Sequence[str]) -> dict[str, Any]:
    """The overrides of a command's options, ``extra``, plus those of its ``--set``
    items; a key that both give is an error (which one would win is not obvious)."""
    given = settings(sets)
    if (both := _common_key(extra, given, "")) is not None:
        raise ConfigError(f"--set {both} repeats an option that sets {both}: give one of them")
    return merge(extra, given)


def _common_key(a: Mapping[str, Any], b: Mapping[str, Any], prefix: str) -> str | None:
    for key in a.keys() & b.keys():
        if isinstance(a[key], Mapping) and isinstance(b[key], Mapping):
            if (inner := _common_key(a[key], b[key], f"{prefix}{key}.")) is not None:
                return inner
        else:
            return f"{prefix}{key}"
    return None


def _show(value: Any) -> str:
    """A value for an error message, bounded (a YAML alias flood must not be expanded)."""
    return _SHORT.repr(value)


_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxstring = 2, 4, 4, 60
MAX_CONFIG_BYTES = LIMITS["config"]


def merge(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Deep-merge ``overrides`` (e.g. CLI options) into ``base``."""
    out = dict(base)
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


#: The config keys that name a file: relative to the config file that gives them.
PATH_KEYS = ("grammar_file",)


def resolve_paths(data: Mapping[str, Any], base: str | Path) -> dict[str, Any]:
    """``data`` (a config file's mapping) with its relative file names made relative to
    ``base``, the directory of that file, and absolute (an absolute name stays)."""
    out = dict(data)
    for key in PATH_KEYS:
        value = out.get(key)
        if isinstance(value, str) and value and not Path(value).is_absolute():
            out[key] = os.path.abspath(Path(base) / value)
    return out


def load_config_file(path: str | Path) -> dict[str, Any]:
    """A config file's mapping, its file names relative to it (:func:`resolve_paths`)."""
    return resolve_paths(load_yaml(path), Path(path).parent)


def load_config(
    cls: type[T], path: str | Path | None, overrides: Mapping[str, Any] | None = None
) -> T:
    """Load, merge CLI overrides into, and validate a config of type ``cls``."""
    data = load_config_file(path) if path is not None else {}
    # Names given on the command line are relative to the working directory: made
    # absolute, a config written elsewhere (reproduce's OUT/config.yaml) still finds them.
    data = resolve_paths(merge(data, overrides or {}), Path.cwd())
    if cls is ExperimentConfig:
        data = with_version_defaults(data)
    config = from_mapping(cls, data)
    config.validate()  # type: ignore[attr-defined]
    return config


def _legacy_values() -> dict[int, dict[str, Any]]:
    """For each older config version, the values of its time for the keys every later
    version changed or added (snakebot.migrations.CONFIG_VERSIONS)."""
    out: dict[int, dict[str, Any]] = {}
    values: dict[str, Any] = {}
    for version in reversed(CONFIG_VERSIONS[1:]):
        values = merge(values, version.before)
        out[version.number - 1] = values
    return out


#: What a config of each older version means by the keys it omits.
LEGACY_VALUES = _legacy_values()


def with_version_defaults(data: Mapping[str, Any]) -> dict[str, Any]:
    """An experiment config of an older ``config_version`` with the values of its
    time for the keys it does not give (so it means what it meant then)."""
    version = data.get("config_version", CONFIG_VERSION)
    if version == CONFIG_VERSION or version not in LEGACY_VALUES:
        return dict(data)  # a version from the future is refused by validate()
    return merge(LEGACY_VALUES[version], data)


def load_experiment_config(path: str | Path) -> ExperimentConfig:
    """An experiment directory's own config.yaml: one without ``config_version`` was
    written before versions existed (version 1), whatever today's defaults are."""
    data = load_config_file(path)
    data.setdefault("config_version", UNVERSIONED_CONFIG)
    return load_config(ExperimentConfig, None, data)


def dump_yaml(config: Any) -> str:
    return yaml.safe_dump(to_mapping(config), sort_keys=False)
