"""The schema of a config: a tree of frozen dataclasses, each field's default and,
beside it, its range (:func:`~snakebot.config.checks.limited`); each class's
``validate`` checks those and what relates its fields."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

from snakebot.config.checks import Limits, check_limits, limited, require, show
from snakebot.config.operators import (
    BUILT_IN_OPERATORS,
    FunctionBindings,
    Mutations,
    Operator,
    check_function_bindings,
    check_operator,
    operator_choices,
    operator_name,
)
from snakebot.migrations import CONFIG_VERSION

MAX_RUNS = 100_000
MAX_RUN_NUMBER = 10**9
MAX_POPULATION = 1_000_000
MAX_GENERATIONS = 100_000

POSITIVE = Limits(0, low_open=True, text="> 0")
NON_NEGATIVE = Limits(0, text=">= 0")
UNIT = Limits(0, 1, text="in [0, 1]")


def span(low: int, high: int) -> Limits:
    """The integers ``low..high``."""
    return Limits(low, high, text=f"in {low}..{high}")


@dataclass(frozen=True)
class PhysicsConfig:
    """The body, the contacts and the numerics of a trial (docs/physics.md).

    Defaults: the paper's Snakebot (15 spheres of 5 cm, 0.1 kg, joints of +-pi/4),
    and the numerics chosen by the fidelity study in docs/physics.md.
    """

    segments: int = limited(15, span(2, 200))
    radius: float = limited(0.05, POSITIVE)
    mass: float = limited(0.1, POSITIVE)
    angle_limit: float = limited(math.pi / 4, Limits(0, 1.5, True, True, "in (0, 1.5) rad"))
    servo_gain: float = limited(10.0, NON_NEGATIVE)
    max_torque: float = limited(1.0, NON_NEGATIVE)
    friction_mu: float = limited(1.0, NON_NEGATIVE)
    rolling_friction: float = limited(0.01, NON_NEGATIVE)
    rolling_model: Literal["rows", "torque", "none"] = "torque"
    # "slip": each contact's first friction direction along its tangential slip, so
    # sliding friction is isotropic; "axes": ODE's fixed axes (docs/physics.md). Slip
    # chosen by the confirmation study: under it QuickStep's champions hold at the
    # reference, under the axes they did not.
    friction_directions: Literal["axes", "slip"] = "slip"
    contact_erp: float = limited(0.2, UNIT)
    contact_cfm: float = limited(1e-4, NON_NEGATIVE)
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
    erp: float = limited(0.2, UNIT)
    cfm: float = limited(1e-5, NON_NEGATIVE)
    # Chosen by the confirmation study (docs/physics.md): QuickStep at 1.25 ms, a third
    # of dWorldStep's cost; the reference every champion is checked at stays
    # dWorldStep at 1.25 ms (snakebot.fidelity.reference_fidelity).
    solver: Literal["step", "quickstep"] = "quickstep"
    substeps: int = limited(40, span(1, 1000))
    iterations: int = limited(20, span(1, 10000))  # QuickStep only
    ode_seed: int = limited(0, Limits(0, 2**64 - 1, text="in 0..2^64-1"))
    # bytes; ODE's own default
    step_memory_reserve: int = limited(65536, Limits(0, 2**30, text="in 0..2^30 bytes"))
    # rad; the body starts straight along this heading
    initial_heading: float = limited(0.0, Limits(-100, 100, text="in [-100, 100] rad"))
    control_steps: int = limited(180, span(1, 100000))
    control_dt: float = limited(0.05, Limits(0, 10, low_open=True, text="in (0, 10] s"))
    max_speed: float = limited(50.0, POSITIVE)
    max_joint_gap: float = limited(0.025, POSITIVE)

    @property
    def joints(self) -> int:
        """Joints of the body: one between each two spheres."""
        return self.segments - 1

    @property
    def body_length(self) -> float:
        """The body's length in metres (the spheres end to end)."""
        return 2.0 * self.radius * self.segments

    def validate(self, where: str = "physics") -> None:
        """The core's own checks (cpp/snakebot_sim.cpp, check_params), at the door: the
        limits declared beside the fields (tests/test_config_limits.py probes the core at them)."""
        check_limits(self, where)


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
        require(
            self.max_size >= self.init_max_depth,
            f"{where}.max_size",
            f"({self.max_size}) must be >= init_max_depth ({self.init_max_depth}): a tree of "
            "depth d has at least d symbols",
        )

    def _check_shape(self, where: str) -> None:
        # The generator itself copes with any of these (a single terminal at worst).
        deepest = MAX_TREE_DEPTH
        for name, high in (
            ("max_depth", deepest),
            ("max_size", 100_000),
            ("init_min_depth", deepest),
            ("init_max_depth", deepest),
        ):
            value = getattr(self, name)
            require(
                not isinstance(value, bool) and isinstance(value, int) and 1 <= value <= high,
                f"{where}.{name}",
                f"must be an integer in 1..{high}, got {show(value)}",
            )
        require(
            self.init_min_depth <= self.init_max_depth,
            f"{where}.init_min_depth",
            f"({self.init_min_depth}) must be <= init_max_depth ({self.init_max_depth})",
        )
        require(
            self.init_max_depth <= self.max_depth,
            f"{where}.init_max_depth",
            f"({self.init_max_depth}) must be <= max_depth ({self.max_depth})",
        )


@dataclass(frozen=True)
class EvolutionConfig:
    """The generation loop (paper Table 1; readings in docs/fidelity.md)."""

    population: int = limited(200, span(2, MAX_POPULATION))
    tournament_size: int = 2
    elitism: int = 4
    reproduction_ratio: float = limited(0.1, UNIT)
    mutation_probability: float = limited(0.01, UNIT)
    target_fitness: float = 100.0
    max_generations: int = limited(30, span(0, MAX_GENERATIONS))
    stagnation_generations: int = limited(16, span(1, MAX_GENERATIONS))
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
        """The declared limits, the counts within population, the operators' names."""
        check_limits(self, where)
        require(
            1 <= self.tournament_size <= self.population,
            f"{where}.tournament_size",
            "must be in 1..population",
        )
        require(
            0 <= self.elitism < self.population, f"{where}.elitism", "must be in 0..population-1"
        )
        for kind in BUILT_IN_OPERATORS:
            for key, choice in operator_choices(getattr(self, kind), f"{where}.{kind}"):
                check_operator(kind, choice.name, key)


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
    trials: int = limited(4, span(1, 64))
    heading_step_deg: float = limited(CHAOS_STEP_DEG, Limits(0, 360, text="in [0, 360]"))
    aggregate: Literal["mean", "min"] = "mean"
    # 0: no screening, every fitness at full fidelity
    screen_substeps: int = limited(5, span(0, 1000))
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
    # per-trial std / mean of a confirmation's trials
    racing_spread: float = limited(0.2, Limits(0, 10, low_open=True, text="in (0, 10]"))
    racing_z: float = limited(2.0, Limits(0, 10, low_open=True, text="in (0, 10]"))
    # What a best crossing evolution.target_fitness must hold at before a run stops:
    # "reference" measures it again at the reference (dWorldStep 1.25 ms, 4 headings;
    # snakebot.fidelity.reference_fidelity), which is its fitness from then on, and the
    # run goes on unless it is still above the target there; "full" stops on the full
    # fidelity alone (config versions 1-4). With "reference" every best-of-run is also
    # measured at the reference, and its run's result records it.
    stop_confirmation: Literal["full", "reference"] = "reference"

    @property
    def screening(self) -> bool:
        """Whether new individuals are screened at a cheaper fidelity first."""
        return self.screen_substeps > 0

    def validate(self, where: str = "fidelity") -> None:
        """The limits declared beside the fields."""
        check_limits(self, where)


#: An arm of the adaptation sweep: the grammar its runs vary with. G and G* are the
#: paper's; G*+ is G* learned online (beyond the paper, docs/replication.md).
Arm = Literal["G", "G*", "G*+"]
#: Every arm, in the order a sweep runs and reports them.
ARMS: tuple[Arm, ...] = get_args(Arm)


@dataclass(frozen=True)
class AdaptationConfig:
    """Adaptation to damage (paper §3.3); everything else as in ``evolution``.

    ``initialization`` fills generation 0 after the champions: ``grammar``
    draws every individual from the grammar under test (the paper's "190 applying
    the probabilistic context sensitive grammar"), ``ramped`` is ramped
    half-and-half with it (docs/gp.md); it is the adaptation's
    ``evolution.initialization``, so any initialization operator may be named.
    Two departures from the paper, for the contrasts that isolate the grammar
    (docs/replication.md): ``place_champions`` False starts from the grammar alone
    (no healthy best-of-run genotypes; ``seed_champions``, its old spelling, still
    loads); ``crossover`` False makes every offspring a mutated tournament copy (the
    adaptation's ``evolution.crossover: none``; with ``mutation_probability: 1``:
    mutation only). ``arms`` are the grammars compared (:data:`ARMS`); the G*+ arm's
    table learns online with ``online_programs`` and ``online_rate``
    (:mod:`snakebot.grammar.online`).
    """

    damage_levels: tuple[int, ...] = (1, 2, 4, 8)
    runs: int = limited(20, span(1, MAX_RUNS))  # per (damage level, arm)
    # Run indices first_run .. first_run + runs - 1 (each with the seed of run k of a
    # sweep of that level): fresh runs that share nothing with runs 0..first_run-1.
    first_run: int = limited(0, span(0, MAX_RUN_NUMBER))
    population: int = 0  # 0: evolution.population
    mutation_probability: float = limited(0.1, UNIT)
    max_generations: int = limited(30, span(0, MAX_GENERATIONS))
    stop_early: bool = False  # run the full max_generations, so the curves are comparable
    initialization: Operator = "grammar"  # an initialization operator (evolution.initialization)
    place_champions: bool = True  # False: a departure from the paper (contrast a)
    crossover: bool = True  # False: a departure from the paper (contrast b)
    # The grammars compared, each an arm of runs with the same random streams: the
    # paper's G and G*, and G*+ (G* learned online, beyond the paper; docs/replication.md).
    arms: tuple[Arm, ...] = ("G", "G*")
    # G*+: after every generation its table moves toward the distribution of the
    # generation's online_programs fittest distinct programs by online_rate (PGE's
    # learning factor and its single best individual; docs/gp.md).
    online_programs: int = limited(1, span(1, MAX_POPULATION))
    online_rate: float = limited(0.01, UNIT)

    def validate(self, where: str = "adaptation") -> None:
        """The initialization's name, the declared limits, the damage levels and arms."""
        check_operator(
            "initialization", operator_name(self.initialization), f"{where}.initialization"
        )
        require(len(self.damage_levels) > 0, f"{where}.damage_levels", "must not be empty")
        for level in self.damage_levels:
            require(level >= 0, f"{where}.damage_levels", "must hold counts >= 0")
        check_limits(self, where)
        require(
            self.population == 0 or 2 <= self.population <= MAX_POPULATION,
            f"{where}.population",
            f"must be 0 (evolution.population) or in 2..{MAX_POPULATION}",
        )
        require(len(self.arms) > 0, f"{where}.arms", "must name at least one arm (G, G*, G*+)")
        require(
            len(set(self.arms)) == len(self.arms), f"{where}.arms", "must not name an arm twice"
        )


@dataclass(frozen=True)
class ExperimentConfig:
    """One experiment: how many runs, seeded how, evaluated where, and with what."""

    config_version: int = CONFIG_VERSION  # what the keys a config omits mean
    name: str = "experiment"
    purpose: Literal["results", "test"] = "results"  # "test": every report says so
    seed: int = limited(0, Limits(0, 2**128 - 1, text="in 0..2^128-1"))
    runs: int = limited(10, span(1, MAX_RUNS))
    # runs are first_run .. first_run + runs - 1: run k alone = run k of a sweep
    first_run: int = limited(0, span(0, MAX_RUN_NUMBER))
    # 0: one worker process per core
    workers: int = limited(0, Limits(0, 4096, text="in 0..4096 (0 = one per core)"))
    # at most this many trials per task sent to a worker
    batch_size: int = limited(8, span(1, 100_000))
    # runs evolved side by side; 0: one more than the workers
    parallel_runs: int = limited(0, Limits(0, 4096, text="in 0..4096 (0 = workers + 1)"))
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
        """Refuse, in one line naming the key, a value out of range or keys that
        contradict each other (every section's checks, then those across sections)."""
        require(
            not isinstance(self.config_version, bool)
            and self.config_version in range(1, CONFIG_VERSION + 1),
            "config_version",
            f"must be in 1..{CONFIG_VERSION} (this snakegp's), got {self.config_version}",
        )
        check_limits(self, "")
        check_function_bindings(self.grammar_functions)
        self.physics.validate()
        self.gp.validate()
        self.evolution.validate()
        self.adaptation.validate()
        self.fidelity.validate()
        require(
            self.adaptation.population == 0 or self.evolution.elitism < self.adaptation.population,
            "adaptation.population",
            "must be larger than evolution.elitism",
        )
        population = self.adaptation.population or self.evolution.population
        require(
            self.adaptation.online_programs <= population,
            "adaptation.online_programs",
            f"must be at most the adaptation's population ({population})",
        )
        levels = self.adaptation.damage_levels
        require(
            all(level <= self.physics.joints for level in levels),
            "adaptation.damage_levels",
            f"must hold counts in 0..{self.physics.joints} (the segments with a joint): "
            f"physics.segments is {self.physics.segments}, too short for damage level "
            f"{max(levels)}; give adaptation.damage_levels for this body too",
        )
        require(
            len(set(levels)) == len(levels),
            "adaptation.damage_levels",
            "must not name a damage level twice",
        )
