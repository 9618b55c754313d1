"""One GP run: select, vary, evaluate the new, record; a transaction per generation.

The random stream of generation g of a run is drawn from
``SeedSequence(seed, spawn_key=run_spawn_key + (g,))``, so a run resumed after
generation g continues exactly as if it had never stopped, and run k of a
sweep is the same whether it runs alone or among others.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from snakebot.config import EvolutionConfig
from snakebot.evolution.evaluation import Evaluator
from snakebot.evolution.selection import tournament
from snakebot.gp import Genotype, TreeLimits, crossover, mutate, ramped_population
from snakebot.grammar.cfg import Grammar
from snakebot.physics import TrialResult
from snakebot.store import GenerationRecord, IndividualRecord, Store


@dataclass(frozen=True)
class RunSpec:
    """Everything that makes one run what it is."""

    key: str  # unique in the experiment, e.g. "run-03" or "d4-Gstar-run-03"
    ordinal: int  # position in the experiment, for ordering
    seed: int  # the experiment seed
    spawn_key: tuple[int, ...]  # this run's branch of the experiment's SeedSequence
    damaged: tuple[int, ...] = ()
    grammar: str = "G"
    seeds_xml: tuple[str, ...] = ()  # genotypes placed unchanged in generation 0
    stop_early: bool = True  # target fitness and stagnation end the run
    fh: float | None = None  # healthy reference fitness (adaptation): records Fd/Fh

    def as_dict(self) -> dict[str, object]:
        return {
            "key": self.key,
            "seed": self.seed,
            "spawn_key": list(self.spawn_key),
            "damaged": list(self.damaged),
            "grammar": self.grammar,
            "seeds": len(self.seeds_xml),
            "stop_early": self.stop_early,
            "fh": self.fh,
        }

    def rng(self, generation: int) -> np.random.Generator:
        seq = np.random.SeedSequence(self.seed, spawn_key=(*self.spawn_key, generation))
        return np.random.Generator(np.random.PCG64(seq))


@dataclass(frozen=True)
class RunOutcome:
    key: str
    termination: str
    best_fitness: float
    best_generation: int  # the first generation that reached best_fitness
    best_index: int  # position of the best in the LAST generation (elites carry it there)
    best_xml: str
    generations: int  # the last generation's number
    direction_deg: float
    displacement_m: float


@dataclass
class _Population:
    genotypes: list[Genotype]
    origins: list[str]
    results: list[TrialResult]
    hashes: list[str]


OnGeneration = Callable[[RunSpec, GenerationRecord], None]


def _stats(results: Sequence[TrialResult], genotypes: Sequence[Genotype]) -> dict[str, float]:
    fitness = np.array([r.fitness for r in results])
    return {
        "best": float(fitness.max()),
        "mean": float(fitness.mean()),
        "median": float(np.median(fitness)),
        "worst": float(fitness.min()),
        "diversity": len({g.key() for g in genotypes}) / len(genotypes),
    }


def _next_generation(
    pop: _Population,
    rng: np.random.Generator,
    grammar: Grammar,
    evo: EvolutionConfig,
    mutation_probability: float,
    limits: TreeLimits,
) -> tuple[list[Genotype], list[str], list[int]]:
    """Elites (indices kept with their fitness), copies, crossover children, mutation."""
    n = len(pop.genotypes)
    fitness = [r.fitness for r in pop.results]
    order = sorted(range(n), key=lambda i: (-fitness[i], i))
    elite_idx = order[: evo.elitism]
    n_copies = min(round(evo.reproduction_ratio * n), n - len(elite_idx))
    offspring: list[Genotype] = []
    origins: list[str] = []
    for _ in range(n_copies):
        offspring.append(pop.genotypes[tournament(fitness, rng, evo.tournament_size)].copy())
        origins.append("copy")
    while len(offspring) < n - len(elite_idx):
        a = pop.genotypes[tournament(fitness, rng, evo.tournament_size)]
        b = pop.genotypes[tournament(fitness, rng, evo.tournament_size)]
        for child in crossover(a, b, rng, limits):
            if len(offspring) < n - len(elite_idx):
                offspring.append(child)
                origins.append("crossover")
    for i in range(len(offspring)):
        if rng.random() < mutation_probability:
            offspring[i] = mutate(offspring[i], grammar, rng, limits)
            origins[i] = "mutation"
    return offspring, origins, elite_idx


def _record(
    store: Store,
    spec: RunSpec,
    generation: int,
    pop: _Population,
    requested: int,
    simulated: int,
    wall_s: float,
    rng_state: Mapping[str, Any],
    extra: Mapping[str, Any],
) -> GenerationRecord:
    stats = _stats(pop.results, pop.genotypes)
    if spec.fh:
        extra = {**extra, "fd_fh": stats["best"] / spec.fh}
    record = GenerationRecord(
        generation=generation, requested=requested, simulated=simulated,
        invalid=sum(not r.valid for r in pop.results), wall_s=wall_s, rng_state=dict(rng_state),
        extra=dict(extra), **stats,
    )  # fmt: skip
    individuals = [
        IndividualRecord(
            i,
            pop.origins[i],
            g.to_xml(),
            pop.hashes[i],
            r.fitness,
            r.valid,
            r.reason,
            r.direction_deg,
            r.displacement_m,
        )
        for i, (g, r) in enumerate(zip(pop.genotypes, pop.results, strict=True))
    ]
    store.commit_generation(spec.key, record, individuals)
    return record


def _initial(
    spec: RunSpec,
    grammar: Grammar,
    evo: EvolutionConfig,
    limits: TreeLimits,
    rng: np.random.Generator,
) -> tuple[list[Genotype], list[str]]:
    seeded = [Genotype.from_xml(x) for x in spec.seeds_xml][: evo.population]
    fresh = ramped_population(grammar, rng, evo.population - len(seeded), limits)
    return seeded + fresh, ["seed"] * len(seeded) + ["init"] * len(fresh)


def _restore(store: Store, spec: RunSpec, generation: int, evaluator: Evaluator) -> _Population:
    """The population of a committed generation, and the run's cache of trials."""
    pop = _Population([], [], [], [])
    for gen, rec in store.individuals(spec.key):
        result = TrialResult(
            rec.fitness, rec.displacement_m, 0.0, 0.0, rec.direction_deg, rec.valid, rec.reason, 0
        )
        evaluator.cache.setdefault(rec.tables_hash, result)
        if gen == generation:
            pop.genotypes.append(Genotype.from_xml(rec.genotype_xml))
            pop.origins.append(rec.origin)
            pop.results.append(result)
            pop.hashes.append(rec.tables_hash)
    return pop


def _termination(
    spec: RunSpec, evo: EvolutionConfig, generation: int, best: float, best_generation: int
) -> str | None:
    if spec.stop_early and best > evo.target_fitness:
        return f"fitness > {evo.target_fitness:g}"
    if generation >= evo.max_generations:
        return f"generations > {evo.max_generations}"
    if spec.stop_early and generation - best_generation >= evo.stagnation_generations:
        return f"no improvement for {evo.stagnation_generations} generations"
    return None


def run_evolution(
    spec: RunSpec,
    store: Store,
    evaluator: Evaluator,
    grammar: Grammar,
    evo: EvolutionConfig,
    limits: TreeLimits,
    mutation_probability: float,
    on_generation: OnGeneration | None = None,
) -> RunOutcome:
    """Run (or resume) one GP run to its termination; every generation is committed."""
    store.ensure_run(spec.key, spec.ordinal, spec.as_dict())
    done = store.generations(spec.key)
    best_so_far = -np.inf
    best_generation = 0
    for rec in done:  # replay the run's history to know its best and its stagnation
        if rec.best > best_so_far:
            best_so_far, best_generation = rec.best, rec.generation
    if done:
        generation = done[-1].generation
        pop = _restore(store, spec, generation, evaluator)
    else:
        generation = 0
        started = time.perf_counter()
        rng = spec.rng(0)
        state = rng.bit_generator.state
        genotypes, origins = _initial(spec, grammar, evo, limits, rng)
        results, hashes, simulated = evaluator.evaluate(genotypes)
        pop = _Population(genotypes, origins, results, hashes)
        record = _record(
            store, spec, 0, pop, len(genotypes), simulated, time.perf_counter() - started, state, {}
        )
        best_so_far, best_generation = record.best, 0
        if on_generation:
            on_generation(spec, record)

    while (reason := _termination(spec, evo, generation, best_so_far, best_generation)) is None:
        generation += 1
        started = time.perf_counter()
        rng = spec.rng(generation)
        state = rng.bit_generator.state
        offspring, origins, elite_idx = _next_generation(
            pop, rng, grammar, evo, mutation_probability, limits
        )
        results, hashes, simulated = evaluator.evaluate(offspring)
        pop = _Population(
            [pop.genotypes[i] for i in elite_idx] + offspring,
            ["elite"] * len(elite_idx) + origins,
            [pop.results[i] for i in elite_idx] + results,
            [pop.hashes[i] for i in elite_idx] + hashes,
        )
        record = _record(
            store,
            spec,
            generation,
            pop,
            len(offspring),
            simulated,
            time.perf_counter() - started,
            state,
            {},
        )
        if record.best > best_so_far:
            best_so_far, best_generation = record.best, generation
        if on_generation:
            on_generation(spec, record)

    fitness = [r.fitness for r in pop.results]
    best_index = max(range(len(fitness)), key=lambda i: (fitness[i], -i))
    best = pop.results[best_index]
    return RunOutcome(
        spec.key,
        reason,
        best.fitness,
        best_generation,
        best_index,
        pop.genotypes[best_index].to_xml(),
        generation,
        best.direction_deg,
        best.displacement_m,
    )
