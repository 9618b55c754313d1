"""`snakegp replay`: an animation (GIF or MP4) of one trial of a genotype or a best-of-run."""

from __future__ import annotations

from pathlib import Path

import click

from snakebot.errors import ConfigError
from snakegp.options import (
    genotype_from,
    genotype_given,
    genotype_options,
    parse_segments,
    trial_options,
)


@click.command()
@genotype_options
@click.option(
    "--from",
    "from_dir",
    type=click.Path(file_okay=False, path_type=Path),
    metavar="DIR",
    help="An experiment directory: replay the best-of-run of --run, with its config and damage.",
)
@click.option("--run", "run_key", metavar="RUN_KEY", help="The run of --from, e.g. run-00.")
@trial_options
@click.option(
    "--fps",
    type=click.IntRange(1, 100),
    default=20,
    show_default=True,
    help="Frames per second of the animation.",
)
@click.option(
    "--frames",
    "max_frames",
    type=click.IntRange(1, 10_000),
    default=120,
    show_default=True,
    help="At most this many frames, evenly spread over the trial.",
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    metavar="FILE.gif|FILE.mp4",
    help="The animation to write (MP4 needs ffmpeg).",
)
@click.option("--force", is_flag=True, help="Replace an existing --out animation.")
def replay(
    program,
    horizontal,
    vertical,
    from_dir,
    run_key,
    segments,
    config_path,
    sets,
    fps,
    max_frames,
    out,
    force,
) -> None:
    """Simulate one trial (or load a recorded best-of-run) and write an animation of it."""
    from snakebot.analysis.animation import check_animation_path, render_animation

    if genotype_given(program, horizontal, vertical) == (from_dir is not None):
        raise click.UsageError("give one of --program, --horizontal/--vertical, --from DIR")
    check_animation_path(out)  # before simulating: a wrong name is a quick error
    if Path(out).exists() and not force:
        raise ConfigError(f"{out} exists: choose another --out, or give --force to replace it")
    if from_dir is not None:
        if segments is not None or config_path is not None or sets:
            raise click.UsageError(
                "--from replays with the experiment's own config and damage: "
                "drop --segments, --config and --set"
            )
        from snakebot.experiments.best_of_run import load_best_of_run
        from snakebot.store.directory import ExperimentDir

        exp = ExperimentDir.open(from_dir)
        if run_key is None:
            keys = ", ".join(r.key for r in exp.store.finished_runs()) or "none finished"
            raise click.UsageError(f"--from needs --run RUN_KEY (runs of {from_dir}: {keys})")
        physics = exp.config().physics
        best = load_best_of_run(exp, run_key, physics)
        trajectory, contacts, segments = best.trajectory, best.ground_contacts, best.damaged
        title = f"{run_key}: fitness {best.fitness:.1f}, {best.gait}"
    else:
        if run_key is not None:
            raise click.UsageError("--run goes with --from DIR")
        from snakebot.experiments.configs import resolve_config
        from snakebot.fidelity import full_fidelity
        from snakebot.gp import angle_tables, recorded_trial

        config = resolve_config(config_path, None, False, {}, sets)
        physics = config.physics
        genotype = genotype_from(program, horizontal, vertical, config)
        segments = parse_segments(segments, physics)
        # the fitness and class an experiment with this config records (simulate's)
        trial = recorded_trial(full_fidelity(config), *angle_tables(genotype, physics), segments)
        trajectory, contacts = trial.recording.trajectory, trial.recording.ground_contacts
        title = f"fitness {trial.result.fitness:.1f}, {trial.gait}"
    if segments:
        title += f", damaged {','.join(map(str, segments))}"
    info = render_animation(
        trajectory,
        dt=physics.control_dt,
        radius=physics.radius,
        path=out,
        damaged=segments,
        ground_contacts=contacts,
        fps=fps,
        max_frames=max_frames,
        title=title,
    )
    click.echo(
        f"{info.path}: {info.frames} frames, {info.width}x{info.height} px, {info.fps} fps, "
        f"{_size(info.path.stat().st_size)}"
    )


def _size(n_bytes: int) -> str:
    if n_bytes >= 1_000_000:
        return f"{n_bytes / 1_000_000:.1f} MB"
    return f"{n_bytes / 1000:.0f} kB"
