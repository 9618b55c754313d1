"""`snakegp evolve`: the healthy-Snakebot experiment (paper §2.3)."""

from __future__ import annotations

from pathlib import Path

import click

from cli.progress import check_resume_flags, execution_options, run_with_progress
from cli.tables import print_evolve_summary
from snakebot.config import ExperimentConfig, load_config
from snakebot.evolution.evolve import run_evolve
from snakebot.experiment import default_out


def overrides(
    runs, population, generations, seed, workers, first_run=None, parallel_runs=None
) -> dict:
    out: dict = {}
    if parallel_runs is not None:
        out["parallel_runs"] = parallel_runs
    if first_run is not None:
        out["first_run"] = first_run
    if runs is not None:
        out["runs"] = runs
    if seed is not None:
        out["seed"] = seed
    if workers is not None:
        out["workers"] = workers
    evolution = {}
    if population is not None:
        evolution["population"] = population
    if generations is not None:
        evolution["max_generations"] = generations
    if evolution:
        out["evolution"] = evolution
    return out


def experiment_options(fn):
    for option in reversed(
        [
            click.option(
                "--config",
                "config_path",
                type=click.Path(dir_okay=False),
                metavar="YAML",
                help="Experiment config (default: the built-in paper settings).",
            ),
            click.option(
                "--out",
                type=click.Path(file_okay=False, path_type=Path),
                help="Experiment directory (default: runs/<command>-<timestamp>).",
            ),
            click.option("--runs", type=int, help="Independent runs (config key runs)."),
            click.option(
                "--first-run",
                type=int,
                help="Number of the first run (first_run): --first-run 3 --runs 1 "
                "repeats run 3 of a sweep alone.",
            ),
            click.option("--population", type=int, help="Population size (evolution.population)."),
            click.option(
                "--generations", type=int, help="Maximum generations (evolution.max_generations)."
            ),
            click.option("--seed", type=int, help="Experiment seed (seed)."),
            click.option(
                "--workers", type=int, help="Worker processes, 0 = one per core (workers)."
            ),
            click.option("--resume", is_flag=True, help="Continue the experiment in --out."),
            click.option("--force", is_flag=True, help="Replace the experiment in --out."),
            click.option("--quiet", is_flag=True, help="No progress display."),
        ]
    ):
        fn = option(fn)
    return execution_options(fn)


def resolve_config(config_path, out, resume, extra):
    """The config: from --config, or on --resume from the experiment directory itself."""
    if resume and config_path is None and out is not None and (out / "config.yaml").is_file():
        config_path = out / "config.yaml"
    return load_config(ExperimentConfig, config_path, extra)


@click.command()
@experiment_options
def evolve(
    config_path, out, runs, first_run, population, generations, seed, workers, parallel_runs, dask,
    resume, force, quiet,
) -> None:  # fmt: skip
    """Evolve Snakebot gaits with strongly typed GP from the grammar G."""
    check_resume_flags(resume, force, out)
    config = resolve_config(
        config_path, out, resume,
        overrides(runs, population, generations, seed, workers, first_run, parallel_runs),
    )  # fmt: skip
    out = out or default_out("evolve")
    summary = run_with_progress(
        config.workers, dask, config.runs, config.evolution.max_generations, quiet,
        lambda executor, on_generation: run_evolve(
            config, out, executor, resume=resume, force=force, on_generation=on_generation
        ),
    )  # fmt: skip
    print_evolve_summary(summary, out)
