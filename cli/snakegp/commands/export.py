"""`snakegp export DIR`: an experiment's results as tidy tables for pandas, R or SQL."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import click

from snakebot.errors import ConfigError
from snakebot.results import COLUMNS, load, tables
from snakebot.store.directory import ExperimentDir
from snakebot.store.files import write_atomic, write_with
from snakegp.render import console


@click.command()
@click.argument("directory", type=click.Path(path_type=Path))
@click.option(
    "--format", "fmt", type=click.Choice(["csv", "jsonl", "parquet"]), default="csv",
    show_default=True, help="CSV, JSON lines, or Parquet (needs the results extra).",
)  # fmt: skip
@click.option(
    "--out", type=click.Path(file_okay=False, path_type=Path),
    help="Where the tables go (default: DIR/export).",
)  # fmt: skip
@click.option("--no-individuals", is_flag=True, help="Leave out the (large) individuals table.")
def export(directory: Path, fmt: str, out: Path | None, no_individuals: bool) -> None:
    """Write runs, generations and individuals as tidy tables: one row per run, per
    generation and per individual, with grammar, damage level, damaged segments,
    seed, Fd/Fh and termination as columns of their own. Also gives a store made
    before them the SQL views v_runs, v_generations and v_individuals."""
    with ExperimentDir.open(directory):  # a clear error for anything but an experiment
        pass
    out = out or directory / "export"
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file, not a directory")
    out.mkdir(parents=True, exist_ok=True)
    _add_views(directory)
    written = []
    if fmt == "parquet":
        frames = load(directory, individuals=not no_individuals)
        for name in COLUMNS:
            if name == "individuals" and no_individuals:
                continue
            path = out / f"{name}.parquet"
            write_with(path, _parquet_writer(getattr(frames, name)))
            written.append(path)
    else:
        rows = tables(directory, individuals=not no_individuals)
        for name, table in rows.items():
            path = out / f"{name}.{fmt}"
            text = _csv(table, list(COLUMNS[name])) if fmt == "csv" else _jsonl(table)
            write_atomic(path, text)
            written.append(path)
    for path in written:
        console().print(f"wrote {path}")


def _parquet_writer(frame: Any) -> Any:
    return lambda fh: frame.to_parquet(fh, index=False)


def _csv(rows: list[dict[str, Any]], columns: list[str]) -> str:
    import io

    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        # repr of a float is exact: the CSV reads back to the same numbers
        writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in columns})
    return buffer.getvalue()


def _jsonl(rows: list[dict[str, Any]]) -> str:
    return "".join(json.dumps(row, allow_nan=False) + "\n" for row in rows)


def _add_views(directory: Path) -> None:
    """Views for a store made before them (a store of schema 1 gains its columns too)."""
    with ExperimentDir.open(directory) as exp:
        if exp.store.has_views():
            return
    with ExperimentDir.open(directory, readonly=False):
        pass  # opening for writing adds what this schema has (columns, views)
