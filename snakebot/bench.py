"""`snakegp bench`: how fast trials go, where the time goes, and how it scales.

The benchmark population is fixed: ``programs`` genotypes from the grammar G
(ramped half-and-half, seed 0) plus the reference serpenoid gait. It is
evaluated through the same path as evolution (genotype -> angle tables -> hash
-> batches -> executor -> results) at the fidelity new individuals are measured
at (the screen, with multi-fidelity evaluation), once per worker count, with
every batch timed inside the worker, so that

- the physics time is what ``simulate`` took in the workers,
- the time outside the physics (GP, hashing, batching, pickling, IPC, idle
  workers at the end) is the rest of ``workers x wall time``,
- the speed-up with N workers is the one-worker wall time over the N-worker one.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from snakebot.config import ExperimentConfig, TreeLimits
from snakebot.evolution.fitness import Evaluator
from snakebot.execution import Executor, make_executor
from snakebot.fidelity import Fidelity, full_fidelity, screen_fidelity
from snakebot.gp import Genotype, ramped_population
from snakebot.grammar.cfg import context_free_grammar
from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables

T = TypeVar("T")
R = TypeVar("R")

#: Targets of scaling, checked (not asserted) by the benchmark.
TARGET_OUTSIDE_SHARE = 0.05
TARGET_LOCAL_EFFICIENCY = 0.90
TARGET_DASK_EFFICIENCY = 0.85


def benchmark_population(programs: int, limits: TreeLimits, seed: int = 0) -> list[Genotype]:
    """The fixed benchmark programs: ``programs`` genotypes from G, seed ``seed``."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
    return ramped_population(context_free_grammar(), rng, programs, limits)


def _warm_up(_: int) -> int:
    import snakebot.physics  # noqa: F401  (imports the compiled core in the worker)

    return 0


def _timed(call: tuple[Callable[[Any], Any], Any]) -> tuple[Any, float]:
    fn, item = call
    start = time.perf_counter()
    out = fn(item)
    return out, time.perf_counter() - start


class TimingExecutor:
    """Wraps an executor; adds up the time its tasks took inside the workers."""

    def __init__(self, inner: Executor) -> None:
        self.inner = inner
        self.workers = inner.workers
        self.task_seconds = 0.0
        self.tasks = 0

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Any:
        """The inner executor's ``submit``, untimed."""
        return self.inner.submit(fn, *args)

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """The inner executor's ``map``, with each task's time inside its worker added to
        ``task_seconds``."""
        timed = self.inner.map(_timed, [(fn, item) for item in items])
        self.task_seconds += sum(seconds for _, seconds in timed)
        self.tasks += len(timed)
        return [out for out, _ in timed]

    def close(self) -> None:
        """Close the inner executor."""
        self.inner.close()

    def describe(self) -> dict[str, Any]:
        """The inner executor's description."""
        return self.inner.describe()


@dataclass(frozen=True)
class PopulationTiming:
    """What one population took on one backend: wall time, time in the physics, trials."""

    backend: str
    workers: int
    trials: int
    wall_s: float
    physics_s: float
    physics_steps: int
    tasks: int

    @property
    def trials_per_s(self) -> float:
        """Trials per second of wall time: the throughput ``snakegp bench`` compares."""
        return self.trials / self.wall_s

    @property
    def us_per_step(self) -> float:
        """Microseconds of physics per simulation step, inside the workers."""
        return 1e6 * self.physics_s / max(1, self.physics_steps)

    @property
    def outside_share(self) -> float:
        """Share of the workers' time not spent in the physics."""
        return max(0.0, 1.0 - self.physics_s / (self.workers * self.wall_s))

    def as_dict(self) -> dict[str, Any]:
        """The timing and its derived rates, as ``snakegp bench`` writes them."""
        return {
            "backend": self.backend,
            "workers": self.workers,
            "trials": self.trials,
            "tasks": self.tasks,
            "wall_s": self.wall_s,
            "physics_s": self.physics_s,
            "trials_per_s": self.trials_per_s,
            "physics_steps": self.physics_steps,
            "us_per_physics_step": self.us_per_step,
            "outside_physics_share": self.outside_share,
        }


def time_population(
    executor: Executor,
    backend: str,
    genotypes: Sequence[Genotype],
    fidelity: Fidelity,
    batch_size: int,
) -> PopulationTiming:
    """Evaluate the benchmark population (plus the reference gait) once, timed."""
    executor.map(_warm_up, range(4 * executor.workers))  # start workers before the clock
    timing = TimingExecutor(executor)
    evaluator = Evaluator(timing, fidelity, (), batch_size)
    start = time.perf_counter()
    tables = [evaluator.tables(g) for g in genotypes]
    tables.append(serpenoid_tables(*REFERENCE_SERPENOID, fidelity.physics))
    simulated = evaluator.evaluate_tables(tables).simulated
    wall = time.perf_counter() - start
    steps = sum(r.physics_steps for r in evaluator.caches[fidelity.name].values())
    return PopulationTiming(
        backend, executor.workers, simulated, wall, timing.task_seconds, steps, timing.tasks
    )


def cache_hit_rate(config: ExperimentConfig, executor: Executor) -> dict[str, Any]:
    """Requested and simulated evaluations of a real (small) evolve run."""
    from snakebot.experiments.evolve import run_evolve

    with tempfile.TemporaryDirectory(prefix="snakegp-bench-") as tmp:
        start = time.perf_counter()
        exp = run_evolve(config, Path(tmp) / "evolve", executor)
        wall = time.perf_counter() - start
        requested, simulated = exp.store.counts()
        exp.close()
    return {
        "runs": config.runs,
        "population": config.evolution.population,
        "max_generations": config.evolution.max_generations,
        "requested": requested,
        "simulated": simulated,
        "hit_rate": 1.0 - simulated / requested if requested else 0.0,
        "wall_s": wall,
    }


def run_bench(
    config: ExperimentConfig,
    programs: int = 200,
    worker_counts: Sequence[int] = (1, 2),
    dask: str | None = "local",
    evolve_population: int = 50,
    evolve_generations: int = 5,
    progress: Callable[[str], None] = lambda _: None,
    repeat: int = 1,
) -> dict[str, Any]:
    """All the figures of ``snakegp bench`` as one JSON-able dict."""
    import snakebot

    genotypes = benchmark_population(programs, config.gp)
    first = screen_fidelity(config) or full_fidelity(config)
    setups = [("local", n) for n in worker_counts] + (
        [("dask", max(worker_counts))] if dask else []
    )
    fastest: dict[tuple[str, int], PopulationTiming] = {}
    # Repeats go round the setups (not one setup K times), so that a machine whose
    # speed drifts biases none of them; the fastest of the K is kept, as timeit does.
    for attempt in range(repeat):
        for backend, n in setups:
            where = f"Dask ({dask})" if backend == "dask" else "local"
            progress(f"benchmark population, {where}, {n} worker(s), pass {attempt + 1}/{repeat}")
            with make_executor(n, dask if backend == "dask" else None) as executor:
                # What a new individual costs: the screen with multi-fidelity evaluation
                timing = time_population(executor, backend, genotypes, first, config.batch_size)
            if (backend, n) not in fastest or timing.wall_s < fastest[backend, n].wall_s:
                fastest[backend, n] = timing
    timings = [fastest[setup] for setup in setups]
    cache = None
    if evolve_generations >= 0 and evolve_population > 0:
        progress("cache hit rate on an evolve run")
        small = replace(
            config,
            runs=1,
            first_run=0,
            evolution=replace(
                config.evolution,
                population=evolve_population,
                max_generations=evolve_generations,
                stagnation_generations=evolve_generations + 1,
            ),
        )
        with make_executor(max(worker_counts)) as executor:
            cache = cache_hit_rate(small, executor)

    single = next((t for t in timings if t.backend == "local" and t.workers == 1), None)
    scaling = []
    for t in timings:
        speedup = single.wall_s / t.wall_s if single else float("nan")
        target = TARGET_DASK_EFFICIENCY if t.backend == "dask" else TARGET_LOCAL_EFFICIENCY
        # How much slower each physics step ran than with one worker: cores that
        # share caches or a host slow each other down, whatever the software does.
        step_slowdown = t.us_per_step / single.us_per_step if single else float("nan")
        scaling.append(
            {
                "backend": t.backend,
                "workers": t.workers,
                "speedup": speedup,
                "efficiency": speedup / t.workers,
                "target_efficiency": target,
                "meets_target": bool(speedup / t.workers >= target) if t.workers > 1 else None,
                "physics_step_slowdown": step_slowdown,
            }
        )
    return {
        "snakegp_version": snakebot.__version__,
        "ode_version": snakebot.ode_version(),
        "population": {"programs": programs, "seed": 0, "plus": "reference serpenoid"},
        "repeat": repeat,
        "physics": {
            "control_steps": config.physics.control_steps,
            "substeps": config.physics.substeps,
            "solver": config.physics.solver,
        },
        "timed_fidelity": first.describe(),
        "timings": [t.as_dict() for t in timings],
        "outside_physics_share": single.outside_share if single else None,
        "outside_physics_target": TARGET_OUTSIDE_SHARE,
        "scaling": scaling,
        "cache": cache,
    }
