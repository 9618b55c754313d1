"""Live progress of a GP experiment: a rich display on a terminal, plain lines otherwise."""

from __future__ import annotations

import sys
import time

import click

from snakebot.evolution.loop import RunSpec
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
                description=f"run {spec.ordinal + 1}/{self.total_runs}",
            )
        elif not self.quiet:
            click.echo(status)

    def close(self) -> None:
        if self._live is not None:
            self._live.stop()
