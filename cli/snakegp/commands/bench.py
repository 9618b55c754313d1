"""`snakegp bench`: trials/s, time per physics step, overhead, cache hits, scaling."""

from __future__ import annotations

import json
from pathlib import Path

import click

from snakebot.config import (
    MAX_GENERATIONS,
    MAX_POPULATION,
    ExperimentConfig,
    load_config,
    with_settings,
)
from snakebot.errors import ConfigError
from snakegp.options import SET_OPTION, check_output, json_with, parse_int_list


@click.command()
@click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False),
    metavar="YAML",
    help="Physics, tree limits and batch size (default: the paper settings).",
)
@click.option(
    "--programs",
    type=int,
    default=200,
    show_default=True,
    help="Programs from G (seed 0) in the benchmark population.",
)
@click.option(
    "--workers",
    "worker_list",
    metavar="N,N,...",
    help="Local worker counts to time (default: 1..cores).",
)
@click.option(
    "--dask",
    default="local",
    show_default=True,
    metavar="ADDRESS|local|none",
    help="Also time a Dask cluster with the largest worker count; 'none' to skip.",
)
@click.option(
    "--evolve-population",
    type=int,
    default=50,
    show_default=True,
    help="Population of the evolve run that measures cache hits (0 skips it).",
)
@click.option(
    "--evolve-generations",
    type=int,
    default=5,
    show_default=True,
    help="Generations of that evolve run.",
)
@click.option(
    "--repeat",
    type=click.IntRange(1, 20),
    default=1,
    show_default=True,
    help="Time every setup this many times (in turn) and keep the fastest.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Also write the JSON results to this file.",
)
@click.option("--force", is_flag=True, help="Replace an --out file that is no bench result.")
@SET_OPTION
def bench(
    config_path,
    programs,
    worker_list,
    dask,
    evolve_population,
    evolve_generations,
    repeat,
    as_json,
    out,
    force,
    sets,
) -> None:
    """Time the fixed benchmark population: trials/s, microseconds per physics step,
    the share of time outside the physics, the cache hit rate of an evolve run, and
    the speed-up with 1..N local workers and on Dask."""
    from snakebot.bench import run_bench
    from snakebot.execution import check_local_workers, default_workers
    from snakebot.store.files import dump_json, write_atomic

    config = load_config(ExperimentConfig, config_path, with_settings({}, sets))
    if out is not None:
        check_output(out, force, lambda p: json_with(p, "population"), "a bench result")
        if not out.parent.is_dir():  # before the minutes of timing, not after
            raise ConfigError(f"--out {out}: no directory {out.parent}")
    if not 1 <= programs <= MAX_POPULATION:
        raise ConfigError(f"--programs must be in 1..{MAX_POPULATION}, got {programs}")
    if evolve_population != 0 and not 2 <= evolve_population <= MAX_POPULATION:
        raise ConfigError(  # one individual is no population: its "hit rate" means nothing
            f"--evolve-population must be 0 (skip) or in 2..{MAX_POPULATION}, "
            f"got {evolve_population}"
        )
    if not 0 <= evolve_generations <= MAX_GENERATIONS:
        raise ConfigError(
            f"--evolve-generations must be in 0..{MAX_GENERATIONS}, got {evolve_generations}"
        )
    counts = parse_int_list(worker_list, "--workers") or tuple(range(1, default_workers() + 1))
    if any(n < 1 for n in counts):
        raise ConfigError("--workers: worker counts must be >= 1")
    for n in counts:
        check_local_workers(n)
    if 1 not in counts:
        counts = (1, *counts)  # speed-ups are relative to one worker
    say = (lambda _: None) if as_json else (lambda text: click.echo(f"bench: {text}", err=True))
    results = run_bench(
        config,
        programs,
        sorted(set(counts)),
        None if dask == "none" else dask,
        evolve_population,
        evolve_generations,
        say,
        repeat,
    )
    if out is not None:
        write_atomic(out, dump_json(results))
    if as_json:
        click.echo(json.dumps(results, indent=2))
    else:
        print_bench(results)


def print_bench(results: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{results['population']['programs']} programs from G + reference gait")
    for column in [
        "backend",
        "workers",
        "trials",
        "wall s",
        "trials/s",
        "µs/step",
        "outside",
        "speed-up",
        "efficiency",
    ]:
        table.add_column(column, justify="right")
    for timing, scale in zip(results["timings"], results["scaling"], strict=True):
        table.add_row(
            timing["backend"],
            str(timing["workers"]),
            str(timing["trials"]),
            f"{timing['wall_s']:.1f}",
            f"{timing['trials_per_s']:.2f}",
            f"{timing['us_per_physics_step']:.0f} ({scale['physics_step_slowdown'] - 1:+.0%})",
            f"{timing['outside_physics_share']:.1%}",
            f"{scale['speedup']:.2f}",
            f"{scale['efficiency']:.0%}"
            + ("" if scale["meets_target"] is None else " ok" if scale["meets_target"] else " LOW"),
        )
    console = Console(width=max(100, Console().width))
    console.print(table)
    console.print(
        "µs/step: in brackets, how much slower a physics step ran than with 1 worker (the "
        "cores slowing each other down)\noutside: share of the workers' time not in the "
        "physics (GP, IPC, idle workers)"
    )
    share = results["outside_physics_share"]
    if share is not None:
        verdict = "ok" if share <= results["outside_physics_target"] else "ABOVE TARGET"
        console.print(
            f"time outside the physics (1 worker): {share:.2%} "
            f"(target <= {results['outside_physics_target']:.0%}: {verdict})"
        )
    cache = results["cache"]
    if cache:
        console.print(
            f"cache: {cache['requested']} evaluations requested, {cache['simulated']} "
            f"simulated: hit rate {cache['hit_rate']:.1%} (1 run, population "
            f"{cache['population']}, {cache['max_generations']} generations)"
        )
