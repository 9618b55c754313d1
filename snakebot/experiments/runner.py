"""What the evolve and adapt experiments share: a directory, its manifest and a sweep.

An experiment is a list of run specs; this module records them in the
manifest, evaluates them with the experiment's fidelity on ``executor``, runs
the sweep with the store as an observer of every run (:class:`StoreRecorder`:
one transaction per generation) and as the history a run resumes from, and
writes each run's best-of-run files as it ends. The two experiments differ only
in their specs, their operators and what they add to the manifest.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

from snakebot.code import OperatorSource, operator_source
from snakebot.config import (
    EvolutionConfig,
    ExperimentConfig,
    FunctionBindings,
    choice_parts,
)
from snakebot.evolution.fitness import Evaluator
from snakebot.evolution.loop import (
    Callback,
    Generation,
    Observer,
    OnGeneration,
    RunOutcome,
    RunSpec,
)
from snakebot.evolution.operators import Operators, operator_sources
from snakebot.evolution.sweep import parallel_runs, run_sweep
from snakebot.execution import Executor
from snakebot.experiments.best_of_run import finish_run
from snakebot.fidelity import full_fidelity, racing, reference_fidelity, screen_fidelity
from snakebot.measures import fitness_choice
from snakebot.store.database import Store
from snakebot.store.directory import ExperimentDir


class StoreRecorder:
    """The observer that keeps a run in the experiment's store: the run when it
    starts, then each generation, its individuals and the fitnesses measured for it,
    in one transaction."""

    def __init__(self, store: Store, committed: Callable[[], None] | None = None) -> None:
        self.store = store
        self.committed = committed  # told after every commit (ExperimentDir.settle)

    def started(self, spec: RunSpec) -> None:
        """Record the run in the store (kept if it is already there: a resume)."""
        self.store.ensure_run(spec.key, spec.ordinal, spec.as_dict())

    def generation(self, spec: RunSpec, generation: Generation) -> None:
        """Commit the generation, its individuals and trials, in one transaction."""
        self.store.commit_generation(
            spec.key, generation.record, generation.individuals(), generation.trials
        )
        if self.committed is not None:
            self.committed()


def run_evaluator(config: ExperimentConfig, executor: Executor, spec: RunSpec) -> Evaluator:
    """A fresh evaluator for one run of the experiment: its fidelities (screen, full,
    racing, and the reference a stop must hold at) on ``executor``, on the run's body
    (damage)."""
    reference = None
    if config.fidelity.stop_confirmation == "reference" and spec.stop_early:
        reference = reference_fidelity(
            config.physics, fitness=fitness_choice(config.evolution.fitness)
        )
    return Evaluator(
        executor,
        full_fidelity(config),
        spec.damaged,
        config.batch_size,
        screen_fidelity(config),
        racing(config),
        reference,
    )


def operator_records(
    evo: EvolutionConfig,
    initialization_key: str = "evolution.initialization",
    functions: FunctionBindings = (),
) -> dict[str, dict[str, Any]]:
    """What an experiment records of the operators ``evo`` names and of the grammar's
    own ``functions`` (key -> name, module file, sha256, source text), found without
    running their code: a resume refuses changed code by digest."""
    sources = [*operator_sources(evo, initialization_key), *function_sources(functions)]
    return {source.key: {**source.record(), "text": source.text} for source in sources}


def function_sources(functions: FunctionBindings) -> list[OperatorSource]:
    """:func:`snakebot.code.operator_source` of each function ``grammar_functions``
    binds, keyed ``grammar_functions.SYMBOL``."""
    out = []
    for symbol, choice in functions:
        key = f"grammar_functions.{symbol}"
        name, params = choice_parts(choice)
        out.append(dataclasses.replace(operator_source(name, key), params=params))
    return out


def run_experiment(
    exp: ExperimentDir,
    config: ExperimentConfig,
    specs: Sequence[RunSpec],
    executor: Executor,
    operators_for: Callable[[RunSpec], Operators],
    on_generation: OnGeneration | None = None,
    on_run: Callable[[RunSpec, RunOutcome], None] | None = None,
    manifest_extra: dict[str, Any] | None = None,
) -> None:
    """Run (or resume) every spec of ``exp`` to its end; the manifest says what ran."""
    streams = {s.key: {"entropy": s.seed, "spawn_key": list(s.spawn_key)} for s in specs}
    exp.write_manifest(config, streams, manifest_extra)
    finished = {r.key for r in exp.store.finished_runs()}
    todo = [s for s in specs if s.key not in finished]
    parallel = parallel_runs(config.parallel_runs, executor.workers, len(todo))
    exp.note_execution({**executor.describe(), "parallel_runs": parallel})

    def finished_run(spec: RunSpec, outcome: RunOutcome) -> None:
        finish_run(exp, spec, outcome, config)
        if on_run:
            on_run(spec, outcome)

    observers: list[Observer] = [StoreRecorder(exp.store, exp.settle)]
    if on_generation:
        observers.append(Callback(on_generation))
    run_sweep(
        todo,
        lambda spec: run_evaluator(config, executor, spec),
        operators_for,
        parallel,
        observers,
        exp.store,
        finished_run,
    )
    exp.finish_manifest()
