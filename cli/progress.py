"""Live progress of a GP experiment: a rich display on a terminal, plain lines otherwise."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import click

from snakebot.evolution.loop import OnGeneration, RunSpec
from snakebot.execution import Executor, make_executor
from snakebot.store import GenerationRecord


class Progress:
    """Called once per committed generation; ``total_generations`` bounds the ETA."""

    def __init__(self, total_runs: int, total_generations: int, quiet: bool = False) -> None:
        self.total_runs = total_runs
        self.total_generations = max(1, total_generations)
        self.quiet = quiet
        self.done_generations = 0
        self.simulated = 0
        self.started = time.perf_counter()
        self._lock = threading.Lock()  # runs of a sweep report from their own threads
        self._live = None
        if not quiet and sys.stdout.isatty():
            from rich.progress import BarColumn, TextColumn, TimeElapsedColumn
            from rich.progress import Progress as RichProgress

            self._live = RichProgress(
                TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                TextColumn("{task.fields[status]}"),
            )  # fmt: skip
            self._task = self._live.add_task("snakegp", total=self.total_generations, status="")
            self._live.start()

    def on_generation(self, spec: RunSpec, record: GenerationRecord) -> None:
        with self._lock:
            self._show(spec, record)

    def _show(self, spec: RunSpec, record: GenerationRecord) -> None:
        self.done_generations += 1
        self.simulated += record.simulated
        elapsed = time.perf_counter() - self.started
        rate = self.simulated / elapsed if elapsed > 0 else 0.0
        per_gen = elapsed / self.done_generations
        remaining = max(0, self.total_generations - self.done_generations)
        eta = remaining * per_gen
        extra = f" Fd/Fh {record.extra['fd_fh']:.2f}" if "fd_fh" in record.extra else ""
        status = (
            f"{spec.key} gen {record.generation}: best {record.best:.1f} "
            f"mean {record.mean:.1f}{extra} | {rate:.1f} trials/s | ETA <= {eta / 60:.1f} min"
        )
        if self._live is not None:
            self._live.update(
                self._task,
                completed=self.done_generations,
                status=status,
                description=f"{self.total_runs} runs",
            )
        elif not self.quiet:
            click.echo(status)

    def close(self) -> None:
        if self._live is not None:
            self._live.stop()


def check_resume_flags(resume: bool, force: bool, out: object) -> None:
    """The usage rules that --resume and --force share in every experiment command."""
    if resume and force:
        raise click.UsageError("--resume and --force exclude each other")
    if resume and out is None:
        raise click.UsageError("--resume needs --out DIR")


def execution_options(fn: Callable[..., Any]) -> Callable[..., Any]:
    """--parallel-runs and --dask: how to compute, never what (results do not change)."""
    fn = click.option(
        "--dask",
        metavar="ADDRESS|local",
        help="Evaluate on a Dask cluster: a scheduler address (tcp://HOST:8786), or 'local' "
        "for a LocalCluster with one single-threaded worker per core (or --workers).",
    )(fn)
    return click.option(
        "--parallel-runs",
        type=int,
        help="Runs evolved side by side, 0 = one more than the workers (parallel_runs).",
    )(fn)


def run_with_progress(
    workers: int,
    dask: str | None,
    total_runs: int,
    generations_per_run: int,
    quiet: bool,
    job: Callable[[Executor, OnGeneration], dict[str, Any]],
) -> dict[str, Any]:
    """Run ``job(executor, on_generation)`` with a live progress display."""
    progress = Progress(total_runs, total_runs * (generations_per_run + 1), quiet)
    try:
        with make_executor(workers, dask) as executor:
            return job(executor, progress.on_generation)
    finally:
        progress.close()
