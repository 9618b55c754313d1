"""Runs of a sweep side by side, so that one run's stragglers do not idle the workers.

Each run is a thread of this process. A thread spends milliseconds preparing a
generation (GP variation) and then waits on the shared executor, while the
trials of the other runs keep the workers busy. Runs share nothing but the
executor and their observers (the store), and each draws from its own random
stream, so the results are those of running them one after another, whatever
the interleaving.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Sequence

from snakebot.evolution.fitness import Evaluator
from snakebot.evolution.loop import (
    Generation,
    Observer,
    RunHistory,
    RunOutcome,
    RunSpec,
    run_evolution,
)
from snakebot.evolution.operators import Operators


class SweepStopped(Exception):
    """Raised inside a run's thread to end it after its last committed generation."""


def parallel_runs(configured: int, workers: int, runs: int) -> int:
    """How many runs proceed at once: ``configured``, or (0) one more than the
    workers, which is enough for the next run's trials to fill a generation's tail."""
    wanted = configured or (1 if workers <= 1 else workers + 1)
    return max(1, min(wanted, runs))


class Sweep:
    """Runs ``run_one(spec)`` for every spec, ``parallel`` at a time.

    The first error of any run stops the others at their next committed
    generation (:meth:`check`; the sweep is each run's last observer) and is
    re-raised by :meth:`run`. Ctrl-C in the main thread does the same; committed
    generations are kept either way.
    """

    def __init__(self, run_one: Callable[[RunSpec], None], parallel: int) -> None:
        self._run_one = run_one
        self._parallel = parallel
        self._stop = threading.Event()
        self._errors: list[BaseException] = []

    def check(self) -> None:
        """Call between generations: ends this run when the sweep is stopping."""
        if self._stop.is_set() and threading.current_thread() is not threading.main_thread():
            raise SweepStopped

    # The sweep observes every run: after each generation the observers before it
    # have seen (the store: committed), the run ends if the sweep is stopping.
    def started(self, spec: RunSpec) -> None:
        """Nothing to do at a run's start."""
        pass

    def generation(self, spec: RunSpec, generation: Generation) -> None:
        """After a committed generation: end this run if the sweep is stopping (:meth:`check`)."""
        self.check()

    def run(self, specs: Sequence[RunSpec]) -> None:
        """Run every spec, ``parallel`` at a time in threads, until all are done or one
        fails; the first error (or Ctrl-C) is re-raised here."""
        if self._parallel <= 1:
            for spec in specs:
                self._run_one(spec)
            return
        todo: queue.SimpleQueue[RunSpec] = queue.SimpleQueue()
        for spec in specs:
            todo.put(spec)
        threads = [
            # Daemon threads: an interrupted sweep must not wait for its runs to end.
            threading.Thread(target=self._worker, args=(todo,), name=f"run-{i}", daemon=True)
            for i in range(min(self._parallel, len(specs)))
        ]
        for thread in threads:
            thread.start()
        try:
            for thread in threads:
                while thread.is_alive():
                    thread.join(timeout=0.2)
        except BaseException:
            self._stop.set()
            raise
        if self._errors:
            raise self._errors[0]

    def _worker(self, todo: queue.SimpleQueue[RunSpec]) -> None:
        while not self._stop.is_set():
            try:
                spec = todo.get_nowait()
            except queue.Empty:
                return
            try:
                self._run_one(spec)
            except SweepStopped:
                return
            except BaseException as exc:  # handed to the main thread
                self._errors.append(exc)
                self._stop.set()
                return


def run_sweep(
    specs: Sequence[RunSpec],
    evaluator_for: Callable[[RunSpec], Evaluator],
    operators_for: Callable[[RunSpec], Operators],
    parallel: int,
    observers: Sequence[Observer] = (),
    history: RunHistory | None = None,
    on_finished: Callable[[RunSpec, RunOutcome], None] | None = None,
) -> None:
    """Run (or, from ``history``, resume) every run of ``specs``, ``parallel`` at a
    time, each told to ``observers``. Each run gets its own evaluator (its own cache,
    which a resumed run rebuilds exactly from the history); ``on_finished`` is called
    with each run's outcome, in its thread, before the next run of that thread starts."""

    def run_one(spec: RunSpec) -> None:
        outcome = run_evolution(
            spec, evaluator_for(spec), operators_for(spec), [*observers, sweep], history
        )
        if on_finished:
            on_finished(spec, outcome)

    sweep = Sweep(run_one, parallel)
    sweep.run(specs)
