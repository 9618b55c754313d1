"""`snakegp adapt`: adaptation of the damaged Snakebot with G against G* (paper §3.3)."""

from __future__ import annotations

from pathlib import Path

import click

from cli.commands.evolve import overrides, resolve_config
from cli.options import parse_int_list
from cli.progress import check_resume_flags, execution_options, run_with_progress
from cli.tables import print_adapt_summary
from snakebot.adaptation import evenly_damaged, run_adapt
from snakebot.errors import DamageError
from snakebot.experiment import default_out


@click.command()
@click.option(
    "--from",
    "healthy",
    required=True,
    type=click.Path(path_type=Path),
    help="The healthy evolve experiment directory.",
)
@click.option(
    "--damaged",
    metavar="N,N,...",
    help="Damage levels: numbers of damaged segments (adaptation.damage_levels).",
)
@click.option(
    "--segments", metavar="S,S,...", help="Choose the damaged segments by hand (one damage level)."
)
@click.option(
    "--grammar",
    "grammar_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Learned grammar G* (default: grammar.json in the --from directory).",
)
@click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False),
    metavar="YAML",
    help="Experiment config (default: the built-in paper settings).",
)
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    help="Experiment directory (default: runs/adapt-<timestamp>).",
)
@click.option("--runs", type=int, help="Runs per damage level and grammar (adaptation.runs).")
@click.option("--population", type=int, help="Population size (evolution.population).")
@click.option("--generations", type=int, help="Generations (adaptation.max_generations).")
@click.option("--seed", type=int, help="Experiment seed (seed).")
@click.option("--workers", type=int, help="Worker processes, 0 = one per core (workers).")
@execution_options
@click.option("--resume", is_flag=True, help="Continue the experiment in --out.")
@click.option("--force", is_flag=True, help="Replace the experiment in --out.")
@click.option("--quiet", is_flag=True, help="No progress display.")
def adapt(
    healthy,
    damaged,
    segments,
    grammar_path,
    config_path,
    out,
    runs,
    population,
    generations,
    seed,
    workers,
    parallel_runs,
    dask,
    resume,
    force,
    quiet,
) -> None:
    """Adapt the healthy best-of-run gaits to damaged bodies, with G and with G*."""
    check_resume_flags(resume, force, out)
    # runs and generations are the adaptation's own keys, not the healthy experiment's
    extra = overrides(None, population, None, seed, workers, parallel_runs=parallel_runs)
    adaptation: dict = {}
    if runs is not None:
        adaptation["runs"] = runs
    if generations is not None:
        adaptation["max_generations"] = generations
    levels = parse_int_list(damaged, "--damaged")
    if levels:
        adaptation["damage_levels"] = list(levels)
    if adaptation:
        extra["adaptation"] = adaptation
    config = resolve_config(config_path, out, resume, extra)
    if segments is not None:
        chosen = parse_int_list(segments, "--segments")
        if len(config.adaptation.damage_levels) != 1 or (levels and levels[0] != len(chosen)):
            raise DamageError(
                "--segments chooses the segments of one damage level: give "
                f"--damaged {len(chosen)} or leave --damaged out"
            )
        damage = {len(chosen): tuple(sorted(set(chosen)))}
    else:
        damage = {n: evenly_damaged(n, config.physics) for n in config.adaptation.damage_levels}
    for level, chosen_segments in damage.items():
        click.echo(f"damage {level}: segments {', '.join(map(str, chosen_segments))}")
    out = out or default_out("adapt")
    total_runs = len(damage) * 2 * config.adaptation.runs
    summary = run_with_progress(
        config.workers, dask, total_runs, config.adaptation.max_generations, quiet,
        lambda executor, on_generation: run_adapt(
            config, healthy, out, executor, damage, grammar_path, resume=resume, force=force,
            on_generation=on_generation,
        ),
    )  # fmt: skip
    print_adapt_summary(summary, out)
