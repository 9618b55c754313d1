"""What the evolve and adapt experiments share: a directory, its manifest and a sweep.

An experiment is a list of run specs; this module records them in the
manifest, evaluates them with the experiment's fidelity on ``executor``, runs
the sweep (resuming what the store holds) and writes each run's best-of-run
files as it ends. The two experiments differ only in their specs, their
operators and what they add to the manifest.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from snakebot.config import ExperimentConfig
from snakebot.evolution.fitness import Evaluator
from snakebot.evolution.loop import OnGeneration, Operators, RunOutcome, RunSpec
from snakebot.evolution.sweep import parallel_runs, run_sweep
from snakebot.execution import Executor
from snakebot.experiments.best_of_run import finish_run
from snakebot.fidelity import full_fidelity, racing, screen_fidelity
from snakebot.store.directory import ExperimentDir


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
    seeds = {s.key: {"entropy": s.seed, "spawn_key": list(s.spawn_key)} for s in specs}
    exp.write_manifest(config, seeds, manifest_extra)
    finished = {r.key for r in exp.store.finished_runs()}
    parallel = parallel_runs(
        config.parallel_runs, executor.workers, sum(s.key not in finished for s in specs)
    )
    exp.note_execution({**executor.describe(), "parallel_runs": parallel})
    full, screen, rule = full_fidelity(config), screen_fidelity(config), racing(config)

    def evaluator_for(spec: RunSpec) -> Evaluator:
        return Evaluator(executor, full, spec.damaged, config.batch_size, screen, rule)

    def finished_run(spec: RunSpec, outcome: RunOutcome) -> None:
        finish_run(exp, spec, outcome, config)
        if on_run:
            on_run(spec, outcome)

    run_sweep(specs, exp.store, evaluator_for, operators_for, parallel, on_generation,
              finished_run)  # fmt: skip
    exp.finish_manifest()
