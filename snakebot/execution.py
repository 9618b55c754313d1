"""Where trials are simulated: a small executor interface and its backends.

The evolution loop only calls :meth:`Executor.map` with a picklable function
and a list of tasks, and receives the results in task order. Any backend that
keeps that promise (in-process, local processes, a Dask cluster) gives the same
results, because a trial depends on nothing but its inputs.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

import numpy as np

from snakebot.config import PhysicsConfig
from snakebot.physics import TrialResult, simulate_batch

T = TypeVar("T")
R = TypeVar("R")


class Executor(Protocol):
    """concurrent.futures-like: ``submit`` one call, ``map`` many in order."""

    workers: int

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Future[R]: ...

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]: ...

    def close(self) -> None: ...


class InlineExecutor:
    """Runs every task in this process: one worker, no pickling, easy to debug."""

    workers = 1

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Future[R]:
        future: Future[R] = Future()
        try:
            future.set_result(fn(*args))
        except BaseException as exc:  # handed to the caller through the future
            future.set_exception(exc)
        return future

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        return [fn(item) for item in items]

    def close(self) -> None:
        pass

    def __enter__(self) -> InlineExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ProcessExecutor:
    """Local worker processes, one trial at a time in each (ODE's global state)."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool = ProcessPoolExecutor(max_workers=workers)

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Future[R]:
        return self._pool.submit(fn, *args)

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        futures = [self._pool.submit(fn, item) for item in items]
        return [f.result() for f in futures]

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> ProcessExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def make_executor(workers: int) -> InlineExecutor | ProcessExecutor:
    """``workers`` processes (0: one per core); a single worker runs in-process."""
    n = workers or default_workers()
    return InlineExecutor() if n == 1 else ProcessExecutor(n)


@dataclass(frozen=True)
class TrialBatch:
    """The unit of work a worker receives: many trials of one body and damage."""

    pitches: np.ndarray  # (trials, control_steps, joints)
    yaws: np.ndarray
    physics: PhysicsConfig
    damaged: tuple[int, ...]


def run_batch(batch: TrialBatch) -> list[TrialResult]:
    """Simulate a batch (module-level, so it pickles to worker processes)."""
    return simulate_batch(batch.pitches, batch.yaws, batch.physics, batch.damaged)


def simulate_tables(
    executor: Executor,
    tables: Sequence[tuple[np.ndarray, np.ndarray]],
    physics: PhysicsConfig,
    damaged: tuple[int, ...],
    batch_size: int,
) -> list[TrialResult]:
    """Simulate (pitch, yaw) pairs through ``executor``, in batches; results in input order."""
    if not tables:
        return []
    # Small enough batches that both workers stay busy to the end of a generation.
    size = max(1, min(batch_size, -(-len(tables) // (2 * executor.workers))))
    batches = [
        TrialBatch(
            np.stack([p for p, _ in tables[i : i + size]]),
            np.stack([y for _, y in tables[i : i + size]]),
            physics,
            damaged,
        )
        for i in range(0, len(tables), size)
    ]
    results: list[TrialResult] = []
    for chunk in executor.map(run_batch, batches):
        results.extend(chunk)
    return results
