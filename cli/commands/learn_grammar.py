"""`snakegp learn-grammar`: learn G* from the best-of-run programs of an experiment."""

from __future__ import annotations

import click

from snakebot.errors import ConfigError


def parse_int(text: str, option: str, low: int, high: int) -> int:
    """An integer option in [low, high], or a one-line ConfigError."""
    try:
        value = int(text)
    except ValueError:
        raise ConfigError(f"{option} must be an integer in {low}..{high}, got {text!r}") from None
    if not low <= value <= high:
        raise ConfigError(f"{option} must be an integer in {low}..{high}, got {value}")
    return value


def parse_float(text: str, option: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{option} must be a number >= 0, got {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise ConfigError(f"{option} must be a finite number >= 0, got {text}")
    return value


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
@click.option("--quiet", "-q", is_flag=True, help="Do not print the table.")
def learn_grammar(
    directory: str, context_depth: str, reward: str, smoothing: str, out: str | None, quiet: bool
) -> None:
    """Learn the probability distribution table of G* (paper Section 3.2, Fig. 7)."""
    from snakebot.grammar.display import console, describe, grammar_table
    from snakebot.grammar.learned import MAX_CONTEXT_DEPTH, LearnedGrammar, output_paths

    depth = parse_int(context_depth, "--context-depth", 0, MAX_CONTEXT_DEPTH)
    pseudo = parse_float(smoothing, "--smoothing")
    grammar = LearnedGrammar.learn_from_experiment(
        directory, context_depth=depth, reward=reward, smoothing=pseudo
    )
    json_path, csv_path = output_paths(directory, out)
    grammar.save(json_path, csv_path)
    screen = console()
    if not quiet:
        screen.print(grammar_table(grammar, title=describe(grammar)))
    else:
        screen.print(describe(grammar))
    screen.print(f"wrote {json_path} and {csv_path}")
