"""Everything the commands show on a terminal: tables of rows, the progress display.

Tables come from :mod:`snakebot.report` as rows (:class:`snakebot.report.tables.Table`);
here they become rich tables. When stdout is not a terminal, the console is wide
enough that no table is cut or wrapped (scripts should read the JSON or CSV
files, not this text).
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click
from rich.console import Console
from rich.table import Table as RichTable

if TYPE_CHECKING:  # annotations only: importing render stays light
    from snakebot.evolution.loop import RunSpec
    from snakebot.records import GenerationRecord
    from snakebot.report.tables import Table

#: The width of a console on a pipe or file: wide enough for every table.
PIPE_WIDTH = 400


def console() -> Console:
    c = Console()
    return c if c.is_terminal else Console(width=PIPE_WIDTH, soft_wrap=True)


def rich_table(table: Table, group_columns: int = 0) -> RichTable:
    """A rich table of ``table``; repeats in the first ``group_columns`` columns are blank
    and each group ends with a rule."""
    out = RichTable(title=table.title or None)
    numeric = [
        all(isinstance(row[i], int | float) or row[i] is None for row in table.rows)
        for i in range(len(table.columns))
    ]
    for column, is_number in zip(table.columns, numeric, strict=True):
        out.add_column(column.name, justify="right" if is_number and table.rows else "left")
    cells = table.formatted()
    for i, row in enumerate(cells):
        shown = list(row)
        same = i > 0 and cells[i - 1][:group_columns] == row[:group_columns]
        if group_columns and same:
            shown[:group_columns] = [""] * group_columns
        last = i == len(cells) - 1 or cells[i + 1][:group_columns] != row[:group_columns]
        out.add_row(*shown, end_section=bool(group_columns) and last)
    return out


def print_table(table: Table, group_columns: int = 0) -> None:
    screen = console()
    screen.print(rich_table(table, group_columns))
    for note in table.notes:
        screen.print(note)


def print_evolve_summary(table: Table, summary: dict[str, Any], out: Path) -> None:
    print_table(table)
    screen = console()
    screen.print(summary["summary"])
    screen.print(
        f"evaluations: {summary['evaluations_requested']} requested, "
        f"{summary['evaluations_simulated']} simulated"
    )
    screen.print(f"results: {out}  (summary.json, store.sqlite, best/, figures/)")


def print_adapt_summary(
    table: Table, summary: dict[str, Any], out: Path, more: Sequence[Table] = ()
) -> None:
    """The recovery table (and ``more``: the tables beyond the paper), the counts, where
    the results are."""
    for shown in (table, *more):
        print_table(shown)
    console().print(
        f"evaluations: {summary['evaluations_requested']} requested, "
        f"{summary['evaluations_simulated']} simulated"
    )
    console().print(f"results: {out}  (summary.json, recovery.csv, recovery.md, figures/)")


class Progress:
    """Called once per committed generation; ``total_generations`` bounds the ETA."""

    def __init__(
        self,
        total_runs: int,
        total_generations: int,
        quiet: bool = False,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.total_runs = total_runs
        self.total_generations = max(1, total_generations)
        self.quiet = quiet
        self.done_generations = 0
        self.simulated = 0
        self.clock = clock
        self.started = clock()
        self.first_done: float | None = None  # when the first generation was committed
        self.stage = ""  # e.g. "healthy", prefixed to every line
        self._lock = threading.Lock()  # runs of a sweep report from their own threads
        self._live = None
        if not quiet and sys.stdout.isatty():
            from rich.progress import BarColumn, TextColumn, TimeElapsedColumn
            from rich.progress import Progress as RichProgress

            self._live = RichProgress(
                TextColumn("{task.description}"),
                BarColumn(),
                TimeElapsedColumn(),
                TextColumn("{task.fields[status]}"),
            )
            self._task = self._live.add_task("snakegp", total=self.total_generations, status="")
            self._live.start()

    def on_generation(self, spec: RunSpec, record: GenerationRecord) -> None:
        with self._lock:
            self._show(spec, record)

    def eta_s(self) -> float | None:
        """Seconds left, from the pace since the first committed generation (which also
        paid for starting the workers, and whose runs all began at once), or None
        before a second generation gives a pace."""
        now = self.clock()
        if self.first_done is None or self.done_generations < 2 or now <= self.first_done:
            return None
        per_gen = (now - self.first_done) / (self.done_generations - 1)
        return max(0, self.total_generations - self.done_generations) * per_gen

    def _show(self, spec: RunSpec, record: GenerationRecord) -> None:
        self.done_generations += 1
        self.simulated += record.simulated
        if self.first_done is None:
            self.first_done = self.clock()
        elapsed = self.clock() - self.started
        rate = self.simulated / elapsed if elapsed > 0 else 0.0
        eta = self.eta_s()
        left = "ETA after the next generation" if eta is None else f"ETA ~{eta / 60:.1f} min"
        extra = f" Fd/Fh {record.extra['fd_fh']:.2f}" if "fd_fh" in record.extra else ""
        stage = f"[{self.stage}] " if self.stage else ""
        status = (
            f"{stage}{spec.key} gen {record.generation}: best {record.best:.1f} "
            f"mean {record.mean:.1f}{extra} | {rate:.1f} trials/s | {left}"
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
