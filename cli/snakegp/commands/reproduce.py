"""`snakegp reproduce`: the paper end to end in one resumable command."""

from __future__ import annotations

from pathlib import Path

import click

from snakebot.config import ExperimentConfig, load_config, with_settings
from snakegp.options import SET_OPTION, note_old_config_keys, run_with_progress, set_resume_hint


@click.command("reproduce")
@click.option(
    "--config",
    "config_path",
    required=True,
    type=click.Path(dir_okay=False),
    metavar="YAML",
    help="The experiment config (experiments/paper.yaml, experiments/replication.yaml).",
)
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="The directory of the whole pipeline (healthy/, adapt/, report.html).",
)
@click.option("--workers", type=int, help="Worker processes, 0 = one per core (workers).")
@click.option(
    "--dask",
    metavar="ADDRESS|local",
    help="Evaluate on a Dask cluster (a scheduler address, or 'local').",
)
@click.option("--quiet", is_flag=True, help="No progress display.")
@SET_OPTION
def reproduce_command(
    config_path: str,
    out: Path,
    workers: int | None,
    dask: str | None,
    quiet: bool,
    sets: tuple[str, ...],
) -> None:
    """Run the healthy experiment, learn G*, run the adaptation sweep at every damage
    level of the config and write the reports, into OUT. Running the same command
    again continues where it stopped (finished stages are kept)."""
    from snakebot.execution import check_local_workers
    from snakebot.pipeline import STAGES, open_pipeline, reproduce

    extra = with_settings({} if workers is None else {"workers": workers}, sets)
    config = load_config(ExperimentConfig, config_path, extra)
    if dask in (None, "local"):  # before OUT is made
        check_local_workers(config.workers)
    pipeline, lock = open_pipeline(config, out)
    import shlex

    again = ["snakegp", "reproduce", "--config", config_path, *(f"--set={s}" for s in sets)]
    set_resume_hint(" ".join(shlex.quote(w) for w in [*again, "--out", str(out)]))
    say = (lambda _text: None) if quiet else click.echo
    try:
        progress_total_runs = len(STAGES)
        done = run_with_progress(
            pipeline.config.workers,
            dask,
            progress_total_runs,
            0,
            quiet,
            lambda executor, on_generation: reproduce(pipeline, executor, on_generation, say),
            total_generations=pipeline.total_generations(),
        )
    finally:
        lock.release()
    click.echo(f"finished stages: {', '.join(done.get('finished', {}))}")
    click.echo(f"results: {out / 'report.html'}")
    note_old_config_keys(config_path, sets)
