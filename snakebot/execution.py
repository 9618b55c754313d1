"""Where trials are simulated: a small executor interface and its backends.

The evolution loop only calls :meth:`Executor.map` with a picklable function
and a list of tasks, and receives the results in task order. Any backend that
keeps that promise (in-process, local processes, a Dask cluster) gives the same
results, because a trial depends on nothing but its inputs. ``map`` may be
called from several threads at once (one per concurrent run of a sweep).
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

import numpy as np

from snakebot.errors import ExecutionError
from snakebot.fidelity import Fidelity, measure
from snakebot.physics import TrialResult

T = TypeVar("T")
R = TypeVar("R")


class Executor(Protocol):
    """concurrent.futures-like: ``submit`` one call, ``map`` many in order."""

    workers: int

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Future[R]:
        """Start one call ``fn(*args)``; its result (or exception) comes through the future."""

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """``fn`` of every item, in the items' order, whatever order they ran in."""

    def close(self) -> None:
        """Stop the workers; the executor is not used again."""

    def describe(self) -> dict[str, Any]:
        """The backend and its worker count, as the manifest records them."""


class InlineExecutor:
    """Runs every task in this process: one worker, no pickling, easy to debug."""

    workers = 1

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Future[R]:
        """Run the call now; a future already done with its result or exception."""
        future: Future[R] = Future()
        try:
            future.set_result(fn(*args))
        except BaseException as exc:  # handed to the caller through the future
            future.set_exception(exc)
        return future

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """``fn`` of every item, one after the other, in this process."""
        return [fn(item) for item in items]

    def close(self) -> None:
        """Nothing to stop."""
        pass

    def describe(self) -> dict[str, Any]:
        """``{"backend": "inline", "workers": 1}``."""
        return {"backend": "inline", "workers": 1}

    def __enter__(self) -> InlineExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ProcessExecutor:
    """Local worker processes, one trial at a time in each (ODE's global state).

    A worker process that dies (killed, out of memory) breaks the whole pool in
    concurrent.futures; the pool is then replaced and the lost tasks run again.
    """

    #: A task list is tried this many times before the error is reported.
    ATTEMPTS = 3

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._lock = threading.Lock()
        self._pool = _new_pool(workers)
        self._closed = False
        self.replaced_pools = 0

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Future[R]:
        """Start one call in a worker process."""
        return self._pool.submit(fn, *args)

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """``fn`` of every item, in order, across the worker processes; a broken pool is
        replaced and the tasks run again, up to :attr:`ATTEMPTS` times."""
        items = list(items)
        for _ in range(self.ATTEMPTS):
            pool = self._pool
            try:
                futures = [pool.submit(fn, item) for item in items]
                return [f.result() for f in futures]
            except BrokenProcessPool:
                if self._closed:  # interrupted (Ctrl-C reaches the workers too): no retry
                    raise
                self._replace(pool)
        raise ExecutionError(
            f"worker processes died {self.ATTEMPTS} times running the same tasks "
            "(out of memory? see dmesg)"
        )

    def _replace(self, broken: ProcessPoolExecutor) -> None:
        with self._lock:
            if self._pool is broken:  # other runs' threads may have replaced it already
                self._pool = _new_pool(self.workers)
                self.replaced_pools += 1
        broken.shutdown(wait=False, cancel_futures=True)

    def close(self) -> None:
        """Stop the worker processes, cancelling what has not started."""
        self._closed = True
        self._pool.shutdown(wait=True, cancel_futures=True)

    def describe(self) -> dict[str, Any]:
        """``{"backend": "processes", "workers": N}``."""
        return {"backend": "processes", "workers": self.workers}

    def __enter__(self) -> ProcessExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _new_pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(
        max_workers=workers, initializer=exit_with_parent, initargs=(os.getpid(),)
    )


def exit_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """Worker initializer: end this worker when the process that started it is gone
    (a driver killed with SIGKILL cannot shut its pool down)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


#: Local worker processes per core at most: a trial is CPU-bound, so more buy
#: nothing, and each process holds an interpreter and ODE (~100 MB).
WORKERS_PER_CORE = 4


def check_local_workers(workers: int, option: str = "--workers") -> int:
    """``workers`` local processes, or an ExecutionError above WORKERS_PER_CORE per core
    this process may use (checked before any process starts)."""
    limit = WORKERS_PER_CORE * default_workers()
    if workers > limit:
        raise ExecutionError(
            f"{option} {workers}: this machine lets snakegp use {default_workers()} "
            f"core(s); at most {limit} local worker processes ({WORKERS_PER_CORE} per core)"
        )
    return workers


class DaskExecutor:
    """Batches of trials on a Dask cluster: ``"local"`` starts a LocalCluster on
    127.0.0.1 with one single-threaded worker process per core (``workers`` of
    them when given); any other address joins an existing scheduler.

    Dask re-runs the tasks of a worker that is lost, elsewhere; since a trial
    depends only on its inputs, the results do not change.
    """

    def __init__(self, address: str, workers: int = 0, connect_timeout_s: float = 10.0) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ExecutionError(
                "--dask needs Dask's distributed scheduler: pip install 'snakegp[dask]'"
            ) from None
        self.address = address
        self._cluster = None
        try:
            if address == "local":
                import dask

                # The workers' statistical profiler samples every thread every 10 ms;
                # measured here it slowed the physics by 3-20% (snakegp bench).
                with dask.config.set({"distributed.worker.profile.enabled": False}):
                    self._cluster = LocalCluster(
                        n_workers=workers or default_workers(),
                        threads_per_worker=1,
                        processes=True,
                        host="127.0.0.1",
                        dashboard_address=None,
                    )
                self._client = Client(self._cluster)
            else:
                self._client = Client(address, timeout=connect_timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            self.close()
            raise ExecutionError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        # Threads, not processes, are what run tasks; ODE runs one trial per process
        # at a time anyway, so workers should be started with --nthreads 1.
        self.workers = max(1, sum(self._client.nthreads().values()))
        self._check_workers()

    def _check_workers(self) -> None:
        """Every worker must simulate with the same snakegp and ODE as this process."""
        ours = simulator_identity()
        try:
            theirs = self._client.run(simulator_identity)
        except Exception as exc:  # e.g. ModuleNotFoundError raised on a worker
            self.close()
            raise ExecutionError(
                f"a Dask worker at {self.address} cannot run snakegp ({exc!r}): "
                "install the same snakegp on every worker"
            ) from None
        wrong = {addr: ident for addr, ident in theirs.items() if ident != ours}
        if wrong:
            self.close()
            addr, ident = next(iter(wrong.items()))
            raise ExecutionError(
                f"{len(wrong)} Dask worker(s) differ from this process, e.g. {addr}: "
                f"{ident} instead of {ours}"
            )

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` this executor submits through."""
        return self._client

    def submit(self, fn: Callable[..., R], /, *args: Any) -> Any:
        """Start one call on the cluster (a Dask future; ``pure=False``: never deduplicated)."""
        return self._client.submit(fn, *args, pure=False)

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """``fn`` of every item on the cluster, gathered in order."""
        futures = self._client.map(fn, list(items), pure=False)
        return list(self._client.gather(futures))

    def describe(self) -> dict[str, Any]:
        """The backend, the address given, the worker count and the scheduler's address."""
        return {
            "backend": "dask",
            "address": self.address,
            "workers": self.workers,
            "scheduler": self._client.scheduler.address,
        }

    def close(self) -> None:
        """Close the client, and the local cluster if this executor started one."""
        client = getattr(self, "_client", None)
        if client is not None:
            client.close()
        if self._cluster is not None:
            self._cluster.close()

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def simulator_identity() -> dict[str, Any]:
    """What a trial's result depends on besides its inputs: the code that computes it."""
    import snakebot

    return {
        "snakegp": snakebot.__version__,
        "ode": snakebot.ode_version(),
        "double_precision": snakebot.ode_double_precision(),
    }


def make_executor(
    workers: int, dask: str | None = None
) -> InlineExecutor | ProcessExecutor | DaskExecutor:
    """``workers`` processes (0: one per core; a single worker runs in-process), or
    a Dask cluster when ``dask`` is an address or ``"local"``."""
    if dask:
        if dask == "local":
            check_local_workers(workers)
        return DaskExecutor(dask, workers)
    n = check_local_workers(workers or default_workers())
    return InlineExecutor() if n == 1 else ProcessExecutor(n)


@dataclass(frozen=True)
class TrialBatch:
    """The unit of work a worker receives: the fitnesses of many genotypes' angle
    tables at one fidelity, on one body and damage."""

    pitches: np.ndarray  # (genotypes, control_steps, joints)
    yaws: np.ndarray
    fidelity: Fidelity
    damaged: tuple[int, ...]


def run_batch(batch: TrialBatch) -> list[TrialResult]:
    """Measure a batch (module-level, so it pickles to worker processes)."""
    return measure(batch.fidelity, batch.pitches, batch.yaws, batch.damaged)


def batch_sizes(trials: int, workers: int, batch_size: int) -> list[int]:
    """Guided batching: up to ``batch_size`` trials per batch while there is much
    left, then smaller and smaller batches (at least 2), so that the last ones
    end together although a trial costs 0.1-5 s depending on the gait."""
    sizes = []
    remaining = trials
    while remaining > 0:
        size = min(batch_size, remaining, max(2, -(-remaining // (4 * workers))))
        sizes.append(size)
        remaining -= size
    return sizes


def simulate_tables(
    executor: Executor,
    tables: Sequence[tuple[np.ndarray, np.ndarray]],
    fidelity: Fidelity,
    damaged: tuple[int, ...],
    batch_size: int,
) -> list[TrialResult]:
    """Measure (pitch, yaw) pairs through ``executor``, in batches; results in input order."""
    if not tables:
        return []
    batches = []
    start = 0
    for size in batch_sizes(len(tables), executor.workers, batch_size):
        part = tables[start : start + size]
        batches.append(
            TrialBatch(
                np.stack([p for p, _ in part]), np.stack([y for _, y in part]), fidelity, damaged
            )
        )
        start += size
    results: list[TrialResult] = []
    for chunk in executor.map(run_batch, batches):
        results.extend(chunk)
    return results
