"""`snakegp learn-grammar`: learn G* from the best-of-run programs of an experiment."""

from __future__ import annotations

from pathlib import Path

import click

from snakebot.errors import ConfigError
from snakegp.options import check_output, first_line_is, json_with, parse_float, parse_int


def output_paths(directory: str | Path, out: str | Path | None) -> tuple[Path, Path]:
    """Where learn-grammar writes: DIR/grammar.{json,csv}, or FILE.json and FILE.csv."""
    base = Path(directory) / "grammar" if out is None else Path(out)
    if base.suffix.lower() in (".json", ".csv"):
        base = base.with_suffix("")
    return base.with_name(base.name + ".json"), base.with_name(base.name + ".csv")


def check_not_anothers(source: Path, json_path: Path) -> None:
    """Refuse an --out inside an experiment directory other than --from's: its
    grammar.json may be the G* a sweep used or another experiment's own."""
    from snakebot.store.database import DB_NAME

    for folder in [json_path.parent, *json_path.parent.parents]:
        if (folder / DB_NAME).is_file():
            if folder.resolve() != source.resolve():
                raise ConfigError(
                    f"--out {json_path.with_suffix('')} lies in the experiment {folder}, not "
                    f"in --from {source}: write G* into its own experiment or outside any"
                )
            return


@click.command("learn-grammar")
@click.option(
    "--from",
    "directory",
    required=True,
    metavar="DIR",
    help="Evolve experiment directory (its summary.json lists the best-of-run programs).",
)
@click.option(
    "--context-depth",
    "context_depth",
    default="1",
    show_default=True,
    metavar="K",
    help="Number of previous rule ids forming the context (0: context-free).",
)
@click.option(
    "--reward",
    type=click.Choice(["count", "fitness"]),
    default="count",
    show_default=True,
    help="Reward per rule application: 1 or the fitness.",
)
@click.option(
    "--smoothing",
    default="0",
    show_default=True,
    metavar="A",
    help="Pseudo-count added to every alternative.",
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    metavar="FILE",
    help="Write FILE.json and FILE.csv instead of DIR/grammar.json and DIR/grammar.csv.",
)
@click.option("--table", "show_table", is_flag=True, help="Print the whole table.")
@click.option(
    "--allow-partial",
    is_flag=True,
    help="Accept an experiment with unfinished runs (learn from the finished ones).",
)
@click.option("--force", is_flag=True, help="Replace --out files that are not learned grammars.")
@click.option("--quiet", "-q", is_flag=True, help="Print only where the files went.")
def learn_grammar(
    directory: str,
    context_depth: str,
    reward: str,
    smoothing: str,
    out: str | None,
    show_table: bool,
    allow_partial: bool,
    force: bool,
    quiet: bool,
) -> None:
    """Learn the probability distribution table of G* (paper Section 3.2, Fig. 7).

    Prints the ten contexts furthest from uniform (all of them with --table;
    `snakegp show-grammar` prints any part later)."""
    from snakebot.experiments.healthy import learn_from_experiment
    from snakebot.grammar import save_grammar
    from snakebot.grammar.files import CSV_HEADER, FORMAT
    from snakebot.grammar.learned import MAX_CONTEXT_DEPTH, MAX_SMOOTHING
    from snakebot.report.grammar import describe, grammar_table
    from snakebot.store.database import DB_NAME
    from snakebot.store.directory import DirectoryLock
    from snakegp.render import console, print_table

    depth = parse_int(context_depth, "--context-depth", 0, MAX_CONTEXT_DEPTH)
    pseudo = parse_float(smoothing, "--smoothing", MAX_SMOOTHING)
    if out is not None and not out.strip():
        raise ConfigError("--out is empty: give a file name (FILE writes FILE.json and FILE.csv)")
    json_path, csv_path = output_paths(directory, out)
    check_not_anothers(Path(directory), json_path)
    check_output(json_path, force, lambda p: json_with(p, "format", FORMAT), "a learned grammar")
    check_output(csv_path, force, lambda p: first_line_is(p, CSV_HEADER), "a grammar table")
    # Writing into an experiment: its writer's lock (not while it evolves, nor between
    # the stages of a reproduce that learns its own G* there).
    into = Path(directory)
    inside = json_path.parent.resolve() == into.resolve()
    lock = DirectoryLock.take(into) if inside and (into / DB_NAME).is_file() else None
    try:
        grammar = learn_from_experiment(
            directory,
            context_depth=depth,
            reward=reward,
            smoothing=pseudo,
            allow_partial=allow_partial,
        )
        save_grammar(grammar, json_path, csv_path)
    finally:
        if lock is not None:
            lock.release()
    never, alternatives = grammar.impossible()
    if never:
        click.echo(
            f"warning: {never} of {alternatives} alternatives have probability 0 (learned from "
            f"{len(grammar.programs)} programs with smoothing {pseudo:g}): G* never chooses "
            "them in those contexts; --smoothing 1 keeps every alternative possible",
            err=True,
        )
    if quiet:
        console().print(describe(grammar))
    elif show_table:
        print_table(grammar_table(grammar), group_columns=3)
    else:
        ranked = grammar.most_biased(10)
        table = grammar_table(grammar, [k for k, _ in ranked], dict(ranked))
        table.title += f"; the {len(ranked)} contexts furthest from uniform (all: --table)"
        print_table(table, group_columns=3)
    console().print(f"wrote {json_path} and {csv_path}")
