"""`snakegp export --from DIR`: an experiment's results as tidy tables for pandas, R or SQL."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from snakebot.errors import ConfigError
from snakegp.options import experiment_from

if TYPE_CHECKING:  # the library is imported when the command runs: --help stays fast
    from snakebot.results import Results

FORMATS = ("csv", "jsonl", "parquet")


def export_files() -> set[str]:
    """What an export directory may hold: it is replaced as a whole, so anything else
    in an --out would be lost."""
    from snakebot.results import COLUMNS, DTYPES_NAME

    return {f"{t}.{f}" for t in COLUMNS for f in FORMATS} | {DTYPES_NAME}


@click.command()
@experiment_from
@click.option(
    "--format",
    "fmt",
    type=click.Choice(FORMATS),
    default="csv",
    show_default=True,
    help="CSV, JSON lines, or Parquet (needs the results extra).",
)
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    help="Where the tables go (default: DIR/export), replaced as a whole.",
)
@click.option(
    "--no-individuals", is_flag=True, help="Leave out the (large) individuals and trials tables."
)
def export(directory: Path, fmt: str, out: Path | None, no_individuals: bool) -> None:
    """Write runs, generations, individuals and trials as tidy tables: one row per run,
    per generation, per individual and per measured fitness, with the arm, damage
    level, damaged segments, seed, Fd/Fh and termination as columns of their own
    (docs/results.md). The tables are read in one transaction and written as one set:
    --out holds this export's tables and nothing else. Also gives a store made before
    them the SQL views v_runs, v_generations, v_individuals and v_trials."""
    from snakebot.results import COLUMNS, LARGE_TABLES, load, tables
    from snakebot.store.directory import ExperimentDir
    from snakebot.store.files import replace_directory
    from snakegp.render import console

    with ExperimentDir.open(directory):  # a clear error for anything but an experiment
        pass
    out = out or directory / "export"
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file, not a directory")
    if out.is_dir() and (
        foreign := sorted(p.name for p in out.iterdir() if p.name not in export_files())
    ):
        raise ConfigError(
            f"--out {out} holds {foreign[0]}, which is no table of an export: an export "
            "replaces its directory as a whole, so give an empty or export directory"
        )
    _add_views(directory)
    names = [n for n in COLUMNS if not (no_individuals and n in LARGE_TABLES)]
    if fmt == "parquet":
        frames = load(directory, individuals=not no_individuals)
        replace_directory(out, lambda new: _write_parquet(new, frames, names))
    else:
        rows = tables(directory, individuals=not no_individuals)
        replace_directory(out, lambda new: _write_text(new, rows, names, fmt))
    for name in names:
        console().print(f"wrote {out / f'{name}.{fmt}'}")


def _write_parquet(new: Path, frames: Results, names: list[str]) -> None:
    from snakebot.store.files import write_with

    for name in names:
        write_with(new / f"{name}.parquet", _parquet_writer(getattr(frames, name)))


def _parquet_writer(frame: Any) -> Any:
    return lambda fh: frame.to_parquet(fh, index=False)


def _write_text(
    new: Path, rows: dict[str, list[dict[str, Any]]], names: list[str], fmt: str
) -> None:
    from snakebot.results import COLUMNS, DTYPES_NAME
    from snakebot.store.files import dump_json, write_atomic

    for name in names:
        columns = list(COLUMNS[name])
        text = _csv(rows[name], columns) if fmt == "csv" else _jsonl(rows[name])
        write_atomic(new / f"{name}.{fmt}", text)
    if fmt == "csv":  # what pandas needs to read the CSV back with its types
        write_atomic(new / DTYPES_NAME, dump_json({n: COLUMNS[n] for n in names}))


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
    """Views for a store made before them, or before their current columns (a store of
    schema 1 gains its columns too)."""
    from snakebot.store.directory import ExperimentDir

    with ExperimentDir.open(directory) as exp:
        if exp.store.has_views():
            return
    with ExperimentDir.open(directory, readonly=False):
        pass  # opening for writing adds what this schema has (columns, views)
