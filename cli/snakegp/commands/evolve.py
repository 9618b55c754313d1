"""`snakegp evolve`: the healthy-Snakebot experiment (paper §2.3)."""

from __future__ import annotations

import click

from snakegp.options import (
    BNF_OPTION,
    check_resume_flags,
    experiment_options,
    overrides,
    resume_command,
    run_with_progress,
    set_resume_hint,
)


@click.command()
@experiment_options
@click.option("--runs", type=int, help="Independent runs (config key runs).")
@click.option(
    "--first-run",
    type=int,
    help="Number of the first run (first_run): --first-run 3 --runs 1 repeats run 3 of a sweep "
    "alone.",
)
@click.option("--population", type=int, help="Population size (evolution.population).")
@click.option("--generations", type=int, help="Maximum generations (evolution.max_generations).")
@BNF_OPTION
def evolve(
    config_path,
    out,
    seed,
    workers,
    resume,
    force,
    quiet,
    sets,
    parallel_runs,
    dask,
    runs,
    first_run,
    population,
    generations,
    bnf,
) -> None:
    """Evolve Snakebot gaits with strongly typed GP from the grammar G.

    --config is required (a resumed experiment has its own): the built-in defaults are
    the paper's protocol, about 11 minutes on 2 cores."""
    from snakebot.experiments.evolve import run_evolve
    from snakebot.report import build_report
    from snakebot.report.evolve import runs_table
    from snakebot.store.directory import default_out
    from snakegp.render import print_evolve_summary

    check_resume_flags(resume, force, out)
    if config_path is None and not resume:
        raise click.UsageError(
            "give --config YAML: experiments/smoke.yaml (a test, under a minute), "
            "experiments/quick.yaml (a few minutes) or experiments/paper.yaml (the paper's "
            "protocol, about 11 minutes on 2 cores)"
        )
    extra = overrides(
        runs=runs,
        first_run=first_run,
        seed=seed,
        workers=workers,
        parallel_runs=parallel_runs,
        grammar_file=bnf,
        **{"evolution.population": population, "evolution.max_generations": generations},
    )
    from snakebot.experiments.configs import resolve_config

    config = resolve_config(config_path, out, resume, extra, sets)
    out = out or default_out("evolve")
    interruption = set_resume_hint(resume_command("evolve", out), out, replacing=force)
    exp = run_with_progress(
        config.workers,
        dask,
        config.runs,
        config.evolution.max_generations,
        quiet,
        lambda executor, on_generation: run_evolve(
            config,
            out,
            executor,
            resume=resume,
            force=force,
            on_generation=on_generation,
            interruption=interruption,
        ),
    )
    with exp:
        print_evolve_summary(runs_table(exp), build_report(exp), out)
