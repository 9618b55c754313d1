"""One GP run: a step from one generation to the next, storage-free, and the run loop.

A generation is made by :func:`first_generation` (generation 0) or :func:`step`
(generation g + 1 from generation g: elites, variation, measurement of the new,
confirmation of the top), from an in-memory :class:`Generation`, the generation's
random stream, the run's :class:`~snakebot.evolution.operators.Operators` and an
:class:`~snakebot.evolution.fitness.Evaluator`; nothing else. A notebook can call
them directly. :func:`run_evolution` is the loop, DEAP eaSimple-like::

    generation = restore(history) or first_generation(spec.rng(0), ...)
    while not (reason := terminated(...)):
        generation = step(generation, spec.rng(generation.number + 1), ...)
        tell every observer

Keeping the generations (the store), showing progress and a hall of fame are
observers of the run (:mod:`snakebot.evolution.observers`); resuming reads the
generations back from a :class:`~snakebot.evolution.observers.RunHistory`.

The random stream of generation g of a run is drawn from
``SeedSequence(seed, spawn_key=run_spawn_key + (g,))``, so a run resumed after
generation g continues exactly as if it had never stopped, and run k of a
sweep is the same whether it runs alone or among others.

With multi-fidelity evaluation (docs/physics.md) new individuals are screened
cheaply; before a generation is done, every individual that ranks among
its top ``max(elitism, 1)`` is measured at full fidelity, which is its fitness
from then on. Elites, the best of every generation, the best-of-run and the
termination test therefore always see full-fidelity fitness.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from snakebot.config import EvolutionConfig
from snakebot.evolution import selection
from snakebot.evolution.fitness import Evaluator
from snakebot.evolution.operators import Operators
from snakebot.gp import Genotype
from snakebot.grammar.cfg import LearningGrammar, RuleSet, counting, usage
from snakebot.physics import TrialResult
from snakebot.records import GenerationRecord, IndividualRecord, TreeShape, TrialRecord


@dataclass(frozen=True)
class RunSpec:
    """Everything that makes one run what it is."""

    key: str  # unique in the experiment, e.g. "run-03" or "d4-Gstar-run-03"
    ordinal: int  # position in the experiment, for ordering
    seed: int  # the experiment seed
    spawn_key: tuple[int, ...]  # this run's branch of the experiment's SeedSequence
    damaged: tuple[int, ...] = ()
    arm: str = "G"  # the grammar the run varies programs with (G, G*, G*+)
    champions_xml: tuple[str, ...] = ()  # genotypes placed unchanged in generation 0
    stop_early: bool = True  # target fitness and stagnation end the run
    fh: float | None = None  # healthy reference fitness (adaptation): records Fd/Fh

    def as_dict(self) -> dict[str, object]:
        """What the store keeps of the spec (the champions as their count; a store of
        schema 2 names the arm ``grammar`` and the count ``seeds``: docs/glossary.md)."""
        return {
            "key": self.key,
            "seed": self.seed,
            "spawn_key": list(self.spawn_key),
            "damaged": list(self.damaged),
            "arm": self.arm,
            "champions": len(self.champions_xml),
            "stop_early": self.stop_early,
            "fh": self.fh,
        }

    def rng(self, generation: int) -> np.random.Generator:
        """The random generator of one generation of this run: its own branch of the
        experiment's SeedSequence, so a resumed run draws what it would have drawn."""
        seq = np.random.SeedSequence(self.seed, spawn_key=(*self.spawn_key, generation))
        return np.random.Generator(np.random.PCG64(seq))


@dataclass(frozen=True)
class RunOutcome:
    """How a run ended (``termination``: why) and its best individual: fitness, the
    generation that first reached it, its genotype and where it went."""

    key: str
    termination: str
    best_fitness: float
    best_generation: int  # the first generation that reached best_fitness
    best_index: int  # position of the best in the LAST generation (elites carry it there)
    best_xml: str
    last_generation: int  # the last generation's number (a count minus one)
    direction_deg: float
    displacement_m: float
    best_fidelity: str = "full"  # the fidelity of best_fitness ("reference": held there)
    reference_fitness: float | None = None  # the best at the stop confirmation's reference


@dataclass(frozen=True)
class Newcomer:
    """A genotype new to a generation, not yet measured, and how it was made.

    Origins: ``champion`` (placed unchanged), ``init`` (drawn from the grammar),
    ``copy`` (a selected parent, by default a tournament winner), ``crossover``, ``mutation``
    (of a copy: one parent; of a crossover child: two). Parents are indices in the
    previous generation, the parent whose tree the child keeps first; ``mutated`` is
    the mutation point (expression, preorder index of the new subtree's root).
    """

    genotype: Genotype
    origin: str
    parents: tuple[int, ...] = ()
    mutated: tuple[str, int] | None = None


@dataclass(frozen=True)
class Offspring:
    """A generation's newcomers, in order, and the grammar's counters over the choices
    that made them (:func:`snakebot.grammar.usage`)."""

    newcomers: tuple[Newcomer, ...]
    usage: dict[str, int]


@dataclass(frozen=True)
class Individual:
    """One individual of a generation: its genotype, where it came from, and its
    fitness (``result``, measured at ``fidelity``) with the hash of its angle tables."""

    genotype: Genotype
    origin: str
    parents: tuple[int, ...]  # indices in the previous generation, the main parent first
    mutated: tuple[str, int] | None  # the mutation point (see Newcomer)
    result: TrialResult
    tables_hash: str
    fidelity: str  # "full", "screen" or "reference"
    # Stopped by a racing confirmation: it keeps its screen fitness for selection but
    # ranks below every other, so it never becomes an elite or a best.
    stopped: bool = False

    @property
    def fitness(self) -> float:
        """The fitness of ``result``, at ``fidelity``."""
        return self.result.fitness

    def carried(self, index: int, origin: str) -> Individual:
        """This individual, unchanged, at the start of the next generation (its parent:
        ``index``, its position in this one)."""
        return dataclasses.replace(self, origin=origin, parents=(index,), mutated=None)

    def as_record(self, idx: int) -> IndividualRecord:
        """The individual as the store keeps it, at position ``idx``."""
        r = self.result
        return IndividualRecord(
            idx=idx,
            origin=self.origin,
            genotype_xml=self.genotype.to_xml(),
            tables_hash=self.tables_hash,
            fitness=r.fitness,
            valid=r.valid,
            reason=r.reason,
            displacement_m=r.displacement_m,
            direction_deg=r.direction_deg,
            fidelity=self.fidelity,
            parents=self.parents,
            shape=_shape(self.genotype),
            mutated=self.mutated,
        )


#: A generation's individuals, in order.
Population = tuple[Individual, ...]


def ranking(pop: Sequence[Individual]) -> list[int]:
    """Indices from the fittest down, stopped ones last; ties go to the earlier index."""
    return sorted(range(len(pop)), key=lambda i: (pop[i].stopped, -pop[i].fitness, i))


def threshold(pop: Sequence[Individual], n: int, level: str) -> float:
    """The n-th best fitness among the individuals measured at ``level`` (what a
    newcomer must beat to enter their top n); -inf while there are fewer."""
    fitness = sorted(i.fitness for i in pop if i.fidelity == level)
    return fitness[-n] if len(fitness) >= n else -np.inf


@dataclass(frozen=True)
class Generation:
    """One generation as a step makes it: its number, its individuals (``population``),
    its logbook line (``record``) and the fitnesses measured for it (``trials``: what a
    resumed run rebuilds its caches from; empty for a generation read back from a
    history)."""

    number: int
    population: Population
    record: GenerationRecord
    trials: tuple[TrialRecord, ...] = ()

    def individuals(self) -> list[IndividualRecord]:
        """The individuals as records, in population order."""
        return [ind.as_record(i) for i, ind in enumerate(self.population)]


#: A progress callback: told of each generation's logbook line (see :class:`Callback`).
OnGeneration = Callable[[RunSpec, GenerationRecord], None]


class Observer(Protocol):
    """What a run tells as it goes: its start, then every generation it makes, in
    order (not those a resumed run read back from its history). The experiments'
    store is one (it commits each generation); :mod:`snakebot.evolution.observers`
    has in-memory ones. An observer that raises ends the run there."""

    def started(self, spec: RunSpec) -> None:
        """Told once, before the run's first new generation."""

    def generation(self, spec: RunSpec, generation: Generation) -> None:
        """Told of every generation the run makes, in order."""


class RunHistory(Protocol):
    """The generations a run kept, to resume it from (the store is one, and
    :class:`~snakebot.evolution.observers.RunMemory`): the logbook lines, the
    individuals of every generation, and every fitness measured."""

    def generations(self, run_key: str) -> list[GenerationRecord]:
        """The logbook lines of a run's kept generations, in order."""

    def individuals(
        self, run_key: str, generation: int | None = None
    ) -> list[tuple[int, IndividualRecord]]:
        """``(generation, individual)`` pairs of a run, of one generation when given."""

    def trials(self, run_key: str) -> list[TrialRecord]:
        """Every fitness measured for a run (what a resumed run rebuilds its caches from)."""


@dataclass(frozen=True)
class Callback:
    """The observer that passes each generation's logbook line to ``on_generation``."""

    on_generation: OnGeneration

    def started(self, spec: RunSpec) -> None:
        """Nothing to tell at the start."""
        pass

    def generation(self, spec: RunSpec, generation: Generation) -> None:
        """Pass the generation's logbook line to ``on_generation``."""
        self.on_generation(spec, generation.record)


# -- the steps --------------------------------------------------------------------------


def initial_population(
    champions: Sequence[Genotype], ops: Operators, rng: np.random.Generator
) -> Offspring:
    """Generation 0: the ``champions`` placed unchanged (at most a population; their
    origin is ``champion``, ``seed`` in a store before schema 4), then the rest made by
    ``ops.initialize`` with the grammar."""
    placed = list(champions)[: ops.evo.population]
    newcomers = [Newcomer(genotype, "champion") for genotype in placed]
    grammar = counting(ops.grammar)
    newcomers += [
        Newcomer(genotype, "init")
        for genotype in ops.initialize(grammar, rng, ops.evo.population - len(placed), ops.limits)
    ]
    return Offspring(tuple(newcomers), usage(grammar))


def select_elites(pop: Sequence[Individual], evo: EvolutionConfig) -> list[int]:
    """The indices of the ``evo.elitism`` fittest individuals (:func:`ranking`'s order),
    carried unchanged into the next generation."""
    return ranking(pop)[: evo.elitism]


def vary(
    pop: Sequence[Individual], rng: np.random.Generator, ops: Operators, room: int
) -> Offspring:
    """``room`` offspring: copies of selected parents (reproduction ratio), then
    crossover children of selected pairs (without crossover: more copies), then
    mutation of each with its probability."""
    evo = ops.evo
    fitness = [ind.fitness for ind in pop]
    grammar = counting(ops.grammar)
    seen: Sequence[float] | Sequence[selection.Contestant] = fitness
    if ops.sees_individuals:  # a selection of individuals (parsimony, one's own)
        seen = tuple(
            selection.Contestant.of(i, ind.genotype, ind.fitness) for i, ind in enumerate(pop)
        )

    def pick() -> int:
        return ops.select(seen, rng, evo)  # type: ignore[arg-type]

    made: list[Newcomer] = []
    copies = round(evo.reproduction_ratio * len(pop)) if ops.crossover else room
    for _ in range(min(copies, room)):
        i = pick()
        made.append(Newcomer(pop[i].genotype.copy(), "copy", (i,)))
    while ops.crossover and len(made) < room:
        a, b = pick(), pick()
        children = ops.crossover(pop[a].genotype, pop[b].genotype, rng, ops.limits)
        for child, parents in zip(children, ((a, b), (b, a)), strict=True):
            if len(made) < room:
                made.append(Newcomer(child, "crossover", parents))
    for i, newcomer in enumerate(made):
        if rng.random() < evo.mutation_probability:
            genotype, point = ops.mutate(newcomer.genotype, grammar, rng, ops.limits)
            made[i] = dataclasses.replace(
                newcomer, genotype=genotype, origin="mutation", mutated=point
            )
    return Offspring(tuple(made), usage(grammar))


def confirm_target(
    pop: Population, evaluator: Evaluator, target: float, n: int
) -> tuple[Population, int]:
    """With a stop confirmation (``evaluator.reference``): while the best of ``pop`` is
    above ``target`` and not yet measured at the reference, measure it there, which is
    its fitness from then on, and confirm the new top ``n`` (:func:`confirm_top`). So a
    best above the target has held at the reference, and a run stops only on one that
    did; a best that did not is ranked by its reference fitness. Returns the population
    so measured and how many were simulated."""
    reference = evaluator.reference
    if reference is None:
        return pop, 0
    simulated = 0
    while True:
        top = ranking(pop)[0]
        best = pop[top]
        if best.fitness <= target or best.fidelity == reference.name:
            return pop, simulated
        tables = evaluator.tables(best.genotype)
        measured = evaluator.evaluate_tables([tables], reference)
        held = dataclasses.replace(best, result=measured.results[0], fidelity=reference.name)
        pop, confirmed = confirm_top(_with(pop, {top: held}), evaluator, n)
        simulated += measured.simulated + confirmed


def confirm_top(pop: Population, evaluator: Evaluator, n: int) -> tuple[Population, int]:
    """Measure at full fidelity every individual that ranks among the top ``n``
    until the top ``n`` are all full-fidelity (with racing: or stopped, and so
    out of the top); returns the population so measured and how many were
    simulated."""
    if evaluator.screen is None:
        return pop, 0
    full = evaluator.full.name
    # measured at the stop confirmation's reference: past full fidelity already
    done = {full} if evaluator.reference is None else {full, evaluator.reference.name}
    simulated = 0
    while todo := [
        i for i in ranking(pop)[:n] if pop[i].fidelity not in done and not pop[i].stopped
    ]:
        confirmed = evaluator.confirm([pop[i].genotype for i in todo], threshold(pop, n, full))
        changes = {
            i: dataclasses.replace(pop[i], stopped=True)
            if result is None
            else dataclasses.replace(pop[i], result=result, fidelity=full)
            for i, result in zip(todo, confirmed.results, strict=True)
        }
        pop = _with(pop, changes)
        simulated += confirmed.simulated
    return pop, simulated


def _with(pop: Population, changes: Mapping[int, Individual]) -> Population:
    """``pop`` with the individuals at the keys of ``changes`` replaced."""
    return tuple(changes.get(i, ind) for i, ind in enumerate(pop))


def terminated(
    spec: RunSpec, evo: EvolutionConfig, generation: int, best: float, best_generation: int
) -> str | None:
    """Why the run ends after ``generation``, or None to go on."""
    if spec.stop_early and best > evo.target_fitness:
        return f"fitness > {evo.target_fitness:g}"
    if generation >= evo.max_generations:
        return f"generations > {evo.max_generations}"
    if spec.stop_early and generation - best_generation >= evo.stagnation_generations:
        return f"no improvement for {evo.stagnation_generations} generations"
    return None


def first_generation(
    rng: np.random.Generator,
    ops: Operators,
    evaluator: Evaluator,
    champions: Sequence[Genotype] = (),
) -> Generation:
    """Generation 0: ``champions`` unchanged, the rest from ``ops.initialize``, measured,
    the top confirmed."""
    started, state = time.perf_counter(), rng.bit_generator.state
    offspring = initial_population(champions, ops, rng)
    return _measured(0, (), offspring, ops, evaluator, started, state)


def step(
    previous: Generation, rng: np.random.Generator, ops: Operators, evaluator: Evaluator
) -> Generation:
    """Generation ``previous.number + 1``: the elites of ``previous``, then its varied
    offspring, measured, the top confirmed."""
    started, state = time.perf_counter(), rng.bit_generator.state
    parents = previous.population
    elites = tuple(parents[i].carried(i, "elite") for i in select_elites(parents, ops.evo))
    offspring = vary(parents, rng, ops, len(parents) - len(elites))
    return _measured(previous.number + 1, elites, offspring, ops, evaluator, started, state)


def _measured(
    number: int,
    elites: Population,
    offspring: Offspring,
    ops: Operators,
    evaluator: Evaluator,
    started: float,
    rng_state: Mapping[str, Any],
) -> Generation:
    """Generation ``number``: the ``elites`` and the ``offspring`` once measured, and
    its top confirmed at full fidelity."""
    newcomers = offspring.newcomers
    measured = evaluator.evaluate([n.genotype for n in newcomers])
    pop = elites + tuple(
        Individual(
            genotype=n.genotype,
            origin=n.origin,
            parents=n.parents,
            mutated=n.mutated,
            result=result,
            tables_hash=key,
            fidelity=measured.fidelity,
        )
        for n, result, key in zip(newcomers, measured.results, measured.hashes, strict=True)
    )
    top_n = max(ops.evo.elitism, 1)
    pop, confirmed = confirm_top(pop, evaluator, top_n)
    pop, held = confirm_target(pop, evaluator, ops.evo.target_fitness, top_n)
    simulated = measured.simulated + confirmed + held
    trials = evaluator.take_fresh(number)
    extra: dict[str, Any] = {}
    if evaluator.screen is not None:  # how many fitnesses were measured at full fidelity
        extra["confirmed"] = sum(t.fidelity == evaluator.full.name for t in trials)
    if evaluator.racing is not None:  # racing: trials measured, individuals stopped
        prefix = f"{evaluator.full.name}#"
        extra["confirmation_trials"] = sum(t.fidelity.startswith(prefix) for t in trials)
        extra["stopped"] = sum(ind.stopped for ind in pop)
    extra["usage"] = offspring.usage  # the grammar's choices and fallbacks
    if isinstance(ops.grammar, LearningGrammar):  # G*+: learns from this generation
        extra[ops.grammar.record_key] = learn_online(ops.grammar, pop)
    record = _record(
        number,
        pop,
        len(newcomers),
        simulated,
        trials,
        time.perf_counter() - started,
        rng_state,
        extra,
    )
    return Generation(number, pop, record, tuple(trials))


# -- the run ----------------------------------------------------------------------------


def run_evolution(
    spec: RunSpec,
    evaluator: Evaluator,
    ops: Operators,
    observers: Sequence[Observer] = (),
    history: RunHistory | None = None,
) -> RunOutcome:
    """Run one GP run to its termination, telling ``observers`` of its start and of
    every generation made; with a ``history`` that holds generations of the run, it
    continues after the last of them exactly as if it had never stopped."""
    for observer in observers:
        observer.started(spec)
    records = history.generations(spec.key) if history is not None else []
    resume_online_grammar(ops, records)
    if history is not None and records:
        generation = restore(history, spec, records[-1], evaluator, ops.grammar.rules)
    else:
        champions = [Genotype.from_xml(x, ops.grammar.rules) for x in spec.champions_xml]
        generation = _relative(first_generation(spec.rng(0), ops, evaluator, champions), spec.fh)
        records = [generation.record]
        _tell(observers, spec, generation)
    best, best_generation = best_so_far(records)
    while not (reason := terminated(spec, ops.evo, generation.number, best, best_generation)):
        rng = spec.rng(generation.number + 1)
        generation = _relative(step(generation, rng, ops, evaluator), spec.fh)
        if generation.record.best > best:
            best, best_generation = generation.record.best, generation.number
        _tell(observers, spec, generation)
    top = ranking(generation.population)[0]
    best_of_run = generation.population[top]
    result = best_of_run.result
    return RunOutcome(
        key=spec.key,
        termination=reason,
        best_fitness=result.fitness,
        best_generation=best_generation,
        best_index=top,
        best_xml=best_of_run.genotype.to_xml(),
        last_generation=generation.number,
        direction_deg=result.direction_deg,
        displacement_m=result.displacement_m,
        best_fidelity=best_of_run.fidelity,
        reference_fitness=_at_reference(best_of_run, evaluator),
    )


def _at_reference(individual: Individual, evaluator: Evaluator) -> float | None:
    """The individual's fitness at the evaluator's stop confirmation (None without one):
    every best-of-run is measured there, whichever way its run ended."""
    reference = evaluator.reference
    if reference is None:
        return None
    if individual.fidelity == reference.name:
        return individual.fitness
    tables = evaluator.tables(individual.genotype)
    return evaluator.evaluate_tables([tables], reference).results[0].fitness


# -- a grammar that learns during the run (G*+) -------------------------------------------


def learn_online(grammar: LearningGrammar, pop: Sequence[Individual]) -> dict[str, Any]:
    """The hook of a :class:`~snakebot.grammar.cfg.LearningGrammar`: once a generation
    is measured (its top confirmed), the run's grammar learns from it, so the next
    generation varies with the result. Returns what it changed, for the generation's
    record."""
    ranked = [(pop[i].genotype, pop[i].fitness) for i in ranking(pop) if not pop[i].stopped]
    return grammar.learn_generation(ranked)


def resume_online_grammar(ops: Operators, history: Sequence[GenerationRecord]) -> None:
    """Put a resumed run's online grammar back where its last committed generation left
    it (the updates its records hold). The grammar must be the run's own and fresh."""
    grammar = ops.grammar
    if not isinstance(grammar, LearningGrammar):
        return
    if grammar.updates:
        raise RuntimeError("an online grammar serves one run, from its start")  # a bug
    grammar.replay_all(rec.extra.get(grammar.record_key) for rec in history)


def _tell(observers: Sequence[Observer], spec: RunSpec, generation: Generation) -> None:
    for observer in observers:
        observer.generation(spec, generation)


def _relative(generation: Generation, fh: float | None) -> Generation:
    """With a healthy reference fitness (adaptation), the record also holds Fd/Fh."""
    if not fh:
        return generation
    record = generation.record
    extra = {**record.extra, "fd_fh": record.best / fh}
    return dataclasses.replace(generation, record=dataclasses.replace(record, extra=extra))


def best_so_far(history: Sequence[GenerationRecord]) -> tuple[float, int]:
    """The best fitness of a run's generations and the first generation that reached it."""
    best, best_generation = -np.inf, 0
    for rec in history:
        if rec.best > best:
            best, best_generation = rec.best, rec.generation
    return float(best), best_generation


def restore(
    history: RunHistory,
    spec: RunSpec,
    last: GenerationRecord,
    evaluator: Evaluator,
    rules: RuleSet | None = None,
) -> Generation:
    """The generation ``last`` of a run's history (its genotypes read with ``rules``,
    the run's grammar), and the run's caches of fitnesses."""
    rows = history.individuals(spec.key)
    trials = history.trials(spec.key)
    if not trials:  # schema 1 kept no trials (snakebot.migrations): each a full-fidelity one
        trials = [_trial_of(gen, rec) for gen, rec in rows]
    for trial in trials:
        evaluator.remember(trial)
    pop = tuple(
        Individual(
            genotype=Genotype.from_xml(rec.genotype_xml, rules),
            origin=rec.origin,
            parents=rec.parents,
            mutated=rec.mutated,
            result=evaluator.caches[rec.fidelity][rec.tables_hash],
            tables_hash=rec.tables_hash,
            fidelity=rec.fidelity,
            stopped=rec.fidelity != evaluator.full.name and evaluator.raced_out(rec.tables_hash),
        )
        for gen, rec in rows
        if gen == last.generation
    )
    return Generation(last.generation, pop, last)


# -- records ----------------------------------------------------------------------------


def _trial_of(generation: int, rec: IndividualRecord) -> TrialRecord:
    return TrialRecord(
        fidelity=rec.fidelity,
        tables_hash=rec.tables_hash,
        generation=generation,
        fitness=rec.fitness,
        valid=rec.valid,
        reason=rec.reason,
        displacement_m=rec.displacement_m,
        direction_deg=rec.direction_deg,
        cpu_s=0.0,
    )


def _shape(genotype: Genotype) -> TreeShape:
    return TreeShape(
        genotype.horizontal.size,
        genotype.horizontal.depth,
        genotype.vertical.size,
        genotype.vertical.depth,
    )


def fidelity_stats(fitness: np.ndarray, fidelity: Sequence[str]) -> dict[str, Any]:
    """``n_full``, ``mean_full``, ..., ``worst_screen`` of one generation: each statistic
    over the individuals of that fidelity alone, as the pooled best/mean/std/worst mix
    full-fidelity fitnesses with screens (std with ddof 0, as the pooled ``std``;
    None where a level has no individual)."""
    out: dict[str, Any] = {}
    levels = np.array(fidelity)
    # "reference" (a best measured again before its run stopped) only where it occurs,
    # so the records of the runs without it stay as they were.
    for level in ("full", "screen", "reference")[: 3 if "reference" in fidelity else 2]:
        values = fitness[levels == level] if len(levels) else fitness[:0]
        out[f"n_{level}"] = int(values.size)
        for name, value in (
            ("best", np.max),
            ("mean", np.mean),
            ("std", np.std),
            ("worst", np.min),
        ):
            out[f"{name}_{level}"] = float(value(values)) if values.size else None
    return out


def _record(
    generation: int,
    pop: Population,
    requested: int,
    simulated: int,
    trials: Sequence[TrialRecord],
    wall_s: float,
    rng_state: Mapping[str, Any],
    extra: dict[str, Any],
) -> GenerationRecord:
    fitness = np.array([ind.fitness for ind in pop])
    shapes = [_shape(ind.genotype) for ind in pop]
    sizes: dict[str, float] = {}
    for name in ("size_h", "depth_h", "size_v", "depth_v"):
        values = [getattr(s, name) for s in shapes]
        sizes[f"{name}_mean"] = float(np.mean(values))
        sizes[f"{name}_max"] = int(max(values))
    best = pop[ranking(pop)[0]].fitness  # never a stopped individual's
    extra = {**extra, **fidelity_stats(fitness, [ind.fidelity for ind in pop])}
    return GenerationRecord(
        generation=generation,
        best=float(best),
        mean=float(fitness.mean()),
        median=float(np.median(fitness)),
        worst=float(fitness.min()),
        diversity=len({ind.genotype.key() for ind in pop}) / len(pop),
        requested=requested,
        simulated=simulated,
        invalid=sum(not ind.result.valid for ind in pop),
        wall_s=wall_s,
        rng_state=dict(rng_state),
        extra=extra,
        std=float(fitness.std()),
        cpu_s=sum(t.cpu_s for t in trials),
        sizes=sizes,
    )
