"""Adaptation of the damaged Snakebot (paper §3.3): G against G*, the same random streams.

Each run starts from the healthy experiment's best-of-run genotypes, unchanged,
plus individuals drawn from the grammar under test (``adaptation.initialization``);
mutation (probability ``adaptation.mutation_probability``) derives new subtrees
with that grammar. ``adaptation.place_champions`` and ``adaptation.crossover``
(False: departures from the paper) leave out the champions or crossover.
Every arm of a damage level (``adaptation.arms``: the paper's G and G*, and G*+,
G* learned online, :mod:`snakebot.grammar.online`) uses the same random streams, so
the arms differ only by the grammar, and an arm's runs are the same whichever
other arms the sweep has. Each G*+ run learns with a table of its own.

What the sweep takes from elsewhere (the healthy best-of-run genotypes, Fh and
the learned grammar) is copied into its store when it starts, and a resumed
sweep reads it from there: re-evolving the healthy experiment or re-learning
the grammar between an interruption and ``--resume`` cannot change a run.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from snakebot.config import (
    ARMS,
    AdaptationConfig,
    EvolutionConfig,
    ExperimentConfig,
    PhysicsConfig,
)
from snakebot.errors import ConfigError, DamageError, StoreError
from snakebot.evolution.loop import OnGeneration, RunSpec
from snakebot.evolution.operators import Operators
from snakebot.execution import Executor
from snakebot.experiments.grammars import configured_rules, grammar_copy
from snakebot.experiments.healthy import best_programs, directory_rules
from snakebot.experiments.runner import operator_records, run_experiment
from snakebot.fidelity import full_fidelity
from snakebot.gp import Genotype, measure_genotype
from snakebot.grammar import ContextFreeGrammar, LearnedGrammar, RuleSet, load_learned_grammar
from snakebot.grammar.cfg import Grammar
from snakebot.grammar.files import from_dict, to_json
from snakebot.grammar.online import OnlineGrammar
from snakebot.migrations import STORED_NAMES, current_names
from snakebot.physics import check_damaged
from snakebot.reading import read_bytes, read_text
from snakebot.store.database import Store
from snakebot.store.directory import ExperimentDir, check_apart, experiment_config_yaml
from snakebot.store.interruption import Interruption

#: spawn_key branch of the experiment seed used by adaptation: (1, damage level, run).
ADAPT_BRANCH = 1


@dataclass(frozen=True)
class ArmKind:
    """What an arm of the sweep is besides its name (one of :data:`snakebot.config.ARMS`)."""

    #: The grammar one run varies with, from the sweep's rules, its G* and its settings.
    #: A grammar that learns (:class:`~snakebot.grammar.cfg.LearningGrammar`) serves one
    #: run: each call makes a fresh one.
    grammar: Callable[[RuleSet, LearnedGrammar, AdaptationConfig], Grammar]
    #: Whether its grammar is G* or learned from it (a sweep without one needs no G*).
    uses_gstar: bool = False
    #: What the reports call it beside its name, if anything ("G* learned online").
    about: str = ""


def _online_grammar(
    _rules: RuleSet, gstar: LearnedGrammar, adaptation: AdaptationConfig
) -> OnlineGrammar:
    return OnlineGrammar(gstar, programs=adaptation.online_programs, rate=adaptation.online_rate)


#: Every arm by name, in the order of :data:`snakebot.config.ARMS`: G over the sweep's
#: rules, the sweep's G*, and G*+ (a G* of its own per run, learned online). A new arm
#: is an entry here and its name in :data:`snakebot.config.Arm` (docs/architecture.md).
ARM_KINDS: dict[str, ArmKind] = {
    "G": ArmKind(lambda rules, _gstar, _adaptation: ContextFreeGrammar(rules)),
    "G*": ArmKind(lambda _rules, gstar, _adaptation: gstar, uses_gstar=True),
    "G*+": ArmKind(_online_grammar, uses_gstar=True, about="G* learned online"),
}


def arm_key(arm: str) -> str:
    """The arm's part of a run key, its name with ``*`` read as ``star`` and ``+`` as
    ``plus``: ``d4-Gstarplus-run-03`` is run 3 of G*+ at damage 4."""
    return arm.replace("*", "star").replace("+", "plus")


def evenly_damaged(count: int, physics: PhysicsConfig) -> tuple[int, ...]:
    """``count`` segments evenly spread along the body: segment floor((i + 1/2) J / count)
    for i = 0..count-1, J = the number of segments with a joint (14). Count 0 is the
    control: the healthy body, evolved on as the damaged ones are."""
    joints = physics.joints
    if not 0 <= count <= joints:
        raise DamageError(f"cannot damage {count} segments: choose 0..{joints}")
    return tuple(int((i + 0.5) * joints / count) for i in range(count))


def level_damage(config: ExperimentConfig) -> dict[int, tuple[int, ...]]:
    """The damaged segments of each damage level of ``config`` (adaptation.damage_levels),
    evenly spread (:func:`evenly_damaged`): what a sweep damages unless told otherwise."""
    return {n: evenly_damaged(n, config.physics) for n in config.adaptation.damage_levels}


def physics_difference(config: ExperimentConfig, healthy: ExperimentConfig) -> str | None:
    """The first physics or fidelity key whose value differs between an adaptation's
    config and its healthy experiment's (``physics.substeps: 5 here, 40 there``), or None."""
    for section in ("physics", "fidelity"):
        ours, theirs = getattr(config, section), getattr(healthy, section)
        for f in dataclasses.fields(ours):
            a, b = getattr(ours, f.name), getattr(theirs, f.name)
            if a != b:
                return f"{section}.{f.name}: {a!r} here, {b!r} in the healthy experiment"
    return None


def check_same_physics(config: ExperimentConfig, healthy: Path, other_physics: bool) -> None:
    """Refuse to adapt under a physics (or fidelity) other than the healthy experiment's,
    unless ``other_physics``: Fh and the champions' fitnesses would be re-measured under it
    and the recovery Fd/Fh would compare two simulators."""
    if other_physics:
        return
    with ExperimentDir.open(healthy) as exp:
        theirs = exp.config()
    if (difference := physics_difference(config, theirs)) is not None:
        raise ConfigError(
            f"the adaptation's physics differs from that of {healthy} ({difference}): "
            "leave the physics and fidelity keys out of --config/--set, or give "
            "--other-physics to adapt under this physics anyway"
        )


def check_same_grammar(rules: RuleSet, healthy: Path) -> None:
    """Refuse to adapt with a grammar other than the healthy experiment's: its champions
    and G* were made with that one."""
    theirs = directory_rules(healthy) if healthy.is_dir() else rules
    if theirs.digest != rules.digest:
        raise ConfigError(
            f"the adaptation's grammar {rules.name} (sha256 {rules.digest[:12]}) is not that "
            f"of {healthy}, {theirs.name} ({theirs.digest[:12]}): its champions and G* were "
            "made with that one; leave grammar_file out of the config (and adapt's --grammar-file)"
        )


def fitness_on(genotype: Genotype, config: ExperimentConfig, damaged: Sequence[int] = ()) -> float:
    """The full-fidelity fitness of a genotype under the experiment's physics."""
    return measure_genotype(full_fidelity(config), genotype, damaged).fitness


@dataclass(frozen=True)
class HealthySnapshot:
    """What an adaptation sweep takes from the healthy experiment and the learned grammar."""

    healthy: str  # the healthy directory it was taken from (informative)
    runs: tuple[str, ...]  # the healthy run keys of the champions
    champions_xml: tuple[str, ...]  # the healthy best-of-run genotypes, in run order
    fh: float  # the best of their healthy full-fidelity fitnesses
    grammar_json: str  # G*, as grammar.json holds it

    def grammar(self, rules: RuleSet | None = None) -> LearnedGrammar:
        """G*, over ``rules`` (the sweep's grammar: G* must have been learned over it)."""
        return from_dict(json.loads(self.grammar_json), rules, label="the sweep's copy of G*")

    def meta(self) -> dict[str, str]:
        """The snapshot as the sweep's store keeps it in its meta table (:meth:`stored`)."""
        return {
            "healthy": self.healthy,
            "healthy_runs": json.dumps(list(self.runs)),
            "healthy_champions": json.dumps(list(self.champions_xml)),
            "fh": repr(self.fh),
            "gstar": self.grammar_json,
        }

    @classmethod
    def take(
        cls,
        healthy: Path,
        grammar_path: Path,
        config: ExperimentConfig,
        allow_partial: bool = False,
        rules: RuleSet | None = None,
    ) -> HealthySnapshot:
        """Take the snapshot from the healthy experiment at ``healthy`` and the G* at
        ``grammar_path``: the best-of-run genotypes, Fh (their best full-fidelity fitness
        under ``config``'s physics) and G*. An unfinished healthy experiment is refused
        unless ``allow_partial``; without G*, only a sweep with no arm using it goes on."""
        if not healthy.is_dir():
            raise StoreError(f"{healthy}: no such healthy experiment directory")
        if not grammar_path.exists() and not any(
            ARM_KINDS[arm].uses_gstar for arm in config.adaptation.arms
        ):
            # No arm varies with G*: the sweep keeps an empty table (every choice G's).
            grammar = LearnedGrammar({}, rules=rules, source="none: no arm uses G*")
        elif not grammar_path.exists():  # anything else there, the reader names (/dev/null)
            raise StoreError(
                f"no learned grammar at {grammar_path}: run `snakegp learn-grammar "
                f"--from {healthy}` first, or give --gstar FILE"
            )
        else:
            grammar = load_learned_grammar(grammar_path, rules)
        bests = best_programs(healthy, rules, kind="evolve", allow_partial=allow_partial)
        return cls(
            str(healthy.resolve()),
            tuple(p.key or f"run-{p.run:02d}" for p in bests),
            tuple(p.genotype.to_xml() for p in bests),
            max(fitness_on(p.genotype, config) for p in bests),
            to_json(grammar),
        )

    @classmethod
    def stored(cls, meta: Mapping[str, str | None]) -> HealthySnapshot | None:
        """The snapshot a sweep's store holds (None for a sweep begun before snapshots),
        from its meta under today's names (:func:`snapshot_meta`)."""
        if not meta.get("healthy_champions") or not meta.get("gstar"):
            return None
        return cls(
            str(meta.get("healthy") or ""),
            tuple(json.loads(meta.get("healthy_runs") or "[]")),
            tuple(json.loads(meta["healthy_champions"] or "[]")),
            float(meta.get("fh") or "nan"),
            str(meta["gstar"]),
        )


#: The meta keys of a sweep's snapshot (HealthySnapshot.meta).
SNAPSHOT_KEYS = ("healthy", "healthy_runs", "healthy_champions", "fh", "gstar")


def snapshot_meta(store: Store) -> dict[str, str]:
    """The snapshot's meta keys a sweep's store holds, under today's names: a sweep of
    store schema 2 kept G* as ``grammar`` and the champions as ``healthy_seeds``
    (:data:`snakebot.migrations.STORED_NAMES`)."""
    older = STORED_NAMES["meta"]
    keys = [*SNAPSHOT_KEYS, *(older[k] for k in SNAPSHOT_KEYS if k in older)]
    found = {key: value for key in keys if (value := store.meta(key)) is not None}
    return current_names(found, "meta")


def adapt_specs(
    config: ExperimentConfig, damage: Mapping[int, tuple[int, ...]], snapshot: HealthySnapshot
) -> list[RunSpec]:
    """The specs of the sweep: for every damage level, every configured arm and every run,
    one run on the damaged ``segments``, its generation 0 starting from the healthy
    champions (unless ``adaptation.place_champions`` is off). Run k of every arm of a
    level has the same random streams and champions."""
    specs: list[RunSpec] = []
    champions = snapshot.champions_xml if config.adaptation.place_champions else ()
    arms = [arm for arm in ARMS if arm in config.adaptation.arms]
    for level, segments in damage.items():
        for arm in arms:
            first = config.adaptation.first_run
            for k in range(first, first + config.adaptation.runs):
                specs.append(
                    RunSpec(
                        key=f"d{level}-{arm_key(arm)}-run-{k:02d}",
                        ordinal=len(specs),
                        seed=config.seed,
                        spawn_key=(ADAPT_BRANCH, level, k),
                        damaged=segments,
                        arm=arm,
                        champions_xml=champions,
                        stop_early=config.adaptation.stop_early,
                        fh=snapshot.fh,
                    )
                )
    return specs


def adaptation_settings(config: ExperimentConfig) -> EvolutionConfig:
    """The loop's settings of an adaptation run: ``evolution`` with what ``adaptation``
    sets in its place (population, generations, mutation probability, the
    initialization operator, and no crossover with ``adaptation.crossover: false``)."""
    return dataclasses.replace(
        config.evolution,
        population=config.adaptation.population or config.evolution.population,
        max_generations=config.adaptation.max_generations,
        mutation_probability=config.adaptation.mutation_probability,
        initialization=config.adaptation.initialization,
        crossover=config.evolution.crossover if config.adaptation.crossover else "none",
    )


def sweep_size(config: ExperimentConfig, levels: int) -> int:
    """How many runs a sweep of ``levels`` damage levels has: one per level, arm and run."""
    return levels * len(config.adaptation.arms) * config.adaptation.runs


def arm_grammar(
    arm: str, rules: RuleSet, gstar: LearnedGrammar, adaptation: AdaptationConfig
) -> Grammar:
    """The grammar one run of ``arm`` varies with (:data:`ARM_KINDS`): G over ``rules``,
    the sweep's G*, or a G*+ of its own (a grammar that learns serves one run)."""
    kind = ARM_KINDS.get(arm)
    if kind is None:  # config validation names the arms
        raise ValueError(f"no grammar for the arm {arm!r}")
    return kind.grammar(rules, gstar, adaptation)


def run_adapt(
    config: ExperimentConfig,
    healthy: Path,
    out: Path,
    executor: Executor,
    damage: Mapping[int, tuple[int, ...]],
    grammar_path: Path | None = None,
    resume: bool = False,
    force: bool = False,
    on_generation: OnGeneration | None = None,
    other_physics: bool = False,
    allow_partial: bool = False,
    interruption: Interruption | None = None,
) -> ExperimentDir:
    """Run (or resume) the adaptation sweep into ``out``; its report is
    :func:`snakebot.report.build_report` of the returned directory. A physics or
    fidelity other than the healthy experiment's is refused unless ``other_physics``
    (:func:`check_same_physics`); ``allow_partial`` accepts a healthy experiment with
    unfinished runs (its champions: those of the finished). ``interruption``, the
    command's clean-up context, learns when ``force`` has replaced the sweep in ``out``."""
    for segments in damage.values():
        check_damaged(segments, config.physics)
    check_apart(healthy, out, "--from")
    rules = configured_rules(config)
    if not resume:
        check_same_physics(config, healthy, other_physics)
        check_same_grammar(rules, healthy)
    given_grammar = grammar_path
    grammar_path = grammar_path or healthy / "grammar.json"
    snapshot = (
        None
        if resume
        else HealthySnapshot.take(healthy, grammar_path, config, allow_partial, rules)
    )
    evo = adaptation_settings(config)
    # Operators: digested without running them, imported once the config is accepted
    # (a new sweep's before anything is made; a resumed one's after the comparison).
    records = operator_records(evo, INITIALIZATION_KEY, config.grammar_functions)
    if not resume:
        Operators.chosen(ContextFreeGrammar(rules), evo, config.gp, INITIALIZATION_KEY)
    if resume and given_grammar is not None:
        check_resumed_grammar(out, given_grammar, rules)
    exp = ExperimentDir.create(
        out,
        "adapt",
        experiment_config_yaml(config),
        resume,
        force,
        grammar_copy(rules),
        records,
        interruption,
    )
    try:
        return _run_sweep(
            exp,
            config,
            healthy,
            executor,
            damage,
            grammar_path,
            snapshot,
            rules,
            evo,
            on_generation,
            given_grammar,
        )
    except BaseException:
        exp.abandon()  # a new sweep that committed nothing leaves nothing
        exp.close()  # and its lock is free for the resume the message may suggest
        raise


def check_resumed_grammar(out: Path, given: Path, rules: RuleSet) -> None:
    """A --gstar on resume must be the G* the sweep started with (its store's copy);
    checked before the sweep is opened for writing, so a refusal changes nothing."""
    with ExperimentDir.open(out) as exp:
        stored = HealthySnapshot.stored(snapshot_meta(exp.store))
    if stored is not None and to_json(load_learned_grammar(given, rules)) != stored.grammar_json:
        raise StoreError(
            f"{out}: --gstar {given} is not the G* the sweep started with (kept in its "
            "store): resume without --gstar"
        )


#: Where an adaptation's initialization operator is named.
INITIALIZATION_KEY = "adaptation.initialization"


def _run_sweep(
    exp: ExperimentDir,
    config: ExperimentConfig,
    healthy: Path,
    executor: Executor,
    damage: Mapping[int, tuple[int, ...]],
    grammar_path: Path,
    snapshot: HealthySnapshot | None,
    rules: RuleSet,
    evo: EvolutionConfig,
    on_generation: OnGeneration | None,
    given_grammar: Path | None = None,
) -> ExperimentDir:
    out = exp.path
    if exp.resumed:
        started = _stored_damage(exp.store.meta("damage"))
        if started is not None and started != dict(damage):
            exp.close()
            raise DamageError(
                f"{out} was started on damage {_describe(started)}, not {_describe(damage)}: "
                "resume it with the segments it started with (or without --segments)"
            )
        snapshot = _resumed_snapshot(exp, healthy, grammar_path)
        # its config, damage, inputs and operators' code accepted: now import them
        Operators.chosen(ContextFreeGrammar(rules), evo, config.gp, INITIALIZATION_KEY)
    else:
        assert snapshot is not None
        damage_json = json.dumps({str(k): list(v) for k, v in damage.items()})
        exp.store.set_meta({**snapshot.meta(), "damage": damage_json})
        exp.write_text("grammar.json", snapshot.grammar_json)
    specs = adapt_specs(config, damage, snapshot)
    gstar = snapshot.grammar(rules)

    def operators_for(spec: RunSpec) -> Operators:
        grammar = arm_grammar(spec.arm, rules, gstar, config.adaptation)
        return Operators.chosen(grammar, evo, config.gp, INITIALIZATION_KEY)

    run_experiment(
        exp,
        config,
        specs,
        executor,
        operators_for,
        on_generation,
        manifest_extra={
            "healthy": snapshot.healthy,
            "fh": snapshot.fh,
            "damage": {str(k): list(v) for k, v in damage.items()},
            "gstar": str(grammar_path),
        },
    )
    return exp


def started_damage(out: Path) -> dict[int, tuple[int, ...]] | None:
    """The damaged segments of each level an existing sweep in ``out`` started with
    (None if it has no store or does not say)."""
    try:
        with ExperimentDir.open(out) as exp:
            return _stored_damage(exp.store.meta("damage"))
    except StoreError:
        return None


def _stored_damage(text: str | None) -> dict[int, tuple[int, ...]] | None:
    if not text:
        return None
    return {int(k): tuple(int(s) for s in v) for k, v in json.loads(text).items()}


def _describe(damage: Mapping[int, tuple[int, ...]]) -> str:
    return "; ".join(f"{level}: segments {','.join(map(str, s))}" for level, s in damage.items())


def _resumed_snapshot(exp: ExperimentDir, healthy: Path, grammar_path: Path) -> HealthySnapshot:
    """The snapshot the sweep started with; for a sweep begun before snapshots were kept,
    one taken now from the sources, if they are provably what the sweep started with."""
    meta = snapshot_meta(exp.store)
    stored = HealthySnapshot.stored(meta)
    if stored is not None:
        return stored
    copy = exp.path / "grammar.json"
    if not copy.is_file() or not grammar_path.is_file():
        raise StoreError(
            f"{exp.path} was started before sweeps kept their inputs, and its grammar "
            "(grammar.json there or in the healthy directory) is gone: it cannot resume"
        )
    if read_bytes(copy, "learned grammar", StoreError) != read_bytes(
        grammar_path, "learned grammar", StoreError
    ):
        raise StoreError(
            f"{grammar_path} changed since {exp.path} started (it no longer matches the copy "
            "there): resuming would mix two grammars"
        )
    champions = tuple(p.genotype.to_xml() for p in best_programs(healthy, kind="evolve"))
    started = _first_champions(exp)
    if started and started != champions:
        raise StoreError(
            f"the best-of-run genotypes of {healthy} changed since {exp.path} started: "
            "resuming would mix two healthy experiments"
        )
    fh = float(meta.get("fh") or "nan")
    runs = tuple(json.loads(meta.get("healthy_runs") or "[]"))
    return HealthySnapshot(
        str(healthy.resolve()),
        runs,
        champions,
        fh,
        read_text(copy, "learned grammar", StoreError),
    )


def _first_champions(exp: ExperimentDir) -> tuple[str, ...]:
    """The healthy genotypes generation 0 of the sweep's first run started from."""
    runs = exp.store.runs()
    if not runs:
        return ()
    first = exp.store.individuals(runs[0].key, 0)
    return tuple(rec.genotype_xml for _, rec in first if rec.origin == "champion")
