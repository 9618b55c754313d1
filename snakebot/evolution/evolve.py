"""The healthy-Snakebot experiment (paper §2.3): independent GP runs from the grammar G."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from snakebot.config import ExperimentConfig, dump_yaml
from snakebot.evolution.evaluation import Evaluator
from snakebot.evolution.loop import OnGeneration, Operators, RunOutcome, RunSpec, run_evolution
from snakebot.evolution.sweep import Sweep, parallel_runs
from snakebot.execution import Executor
from snakebot.experiment import ExperimentDir
from snakebot.fidelity import full_fidelity, screen_fidelity
from snakebot.gp import Genotype
from snakebot.grammar.cfg import context_free_grammar
from snakebot.physics import gait_class

#: spawn_key branch of the experiment seed used by healthy runs: run k uses (0, k).
EVOLVE_BRANCH = 0


def run_key(k: int) -> str:
    return f"run-{k:02d}"


def evolve_specs(config: ExperimentConfig) -> list[RunSpec]:
    return [
        RunSpec(key=run_key(k), ordinal=k, seed=config.seed, spawn_key=(EVOLVE_BRANCH, k))
        for k in range(config.first_run, config.first_run + config.runs)
    ]


def run_evolve(
    config: ExperimentConfig,
    out: Path,
    executor: Executor,
    resume: bool = False,
    force: bool = False,
    on_generation: OnGeneration | None = None,
    on_run: Callable[[RunSpec, RunOutcome], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) the experiment into ``out``; returns the summary."""
    exp, _resumed = ExperimentDir.create(out, "evolve", dump_yaml(config), resume, force)
    specs = evolve_specs(config)
    exp.write_manifest(
        config, {s.key: {"entropy": s.seed, "spawn_key": list(s.spawn_key)} for s in specs}
    )
    ops = Operators(context_free_grammar(), config.evolution, config.gp)
    finished = {r["run_key"] for r in exp.store.runs() if r["status"] == "finished"}
    todo = [s for s in specs if s.key not in finished]
    parallel = parallel_runs(config.parallel_runs, executor.workers, len(todo))
    exp.note_execution({**executor.describe(), "parallel_runs": parallel})

    def run_one(spec: RunSpec) -> None:
        # A cache per run: a resumed run rebuilds exactly its own from the store.
        evaluator = Evaluator(
            executor, full_fidelity(config), (), config.batch_size, screen_fidelity(config)
        )
        outcome = run_evolution(spec, exp.store, evaluator, ops, sweep.watch(on_generation))
        finish_run(exp, spec, outcome, config)
        if on_run:
            on_run(spec, outcome)

    sweep = Sweep(run_one, parallel)
    sweep.run(todo)
    exp.finish_manifest()
    from snakebot.report import build_report

    return build_report(exp)


def finish_run(
    exp: ExperimentDir, spec: RunSpec, outcome: RunOutcome, config: ExperimentConfig
) -> None:
    """Best-of-run files and the run's row; the run is 'finished' only after both."""
    exp.write_best(spec.key, Genotype.from_xml(outcome.best_xml), config.physics, spec.damaged)
    paths = exp.best_paths(spec.key)
    exp.store.finish_run(
        spec.key, outcome.termination, outcome.best_fitness, outcome.best_generation,
        outcome.best_index, outcome.generations,
        {"best_xml": exp.relative(paths["xml"]), "best_sexp": exp.relative(paths["sexp"]),
         "direction_deg": outcome.direction_deg, "displacement_m": outcome.displacement_m,
         "gait": gait_class(outcome.direction_deg, outcome.displacement_m)},
    )  # fmt: skip
