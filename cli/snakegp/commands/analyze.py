"""`snakegp analyze`: the paper's Fig. 3 (central-segment loop, contact tracks) of gaits."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from snakegp.options import (
    check_output,
    genotype_from,
    genotype_given,
    genotype_options,
    json_with,
    parse_segments,
    trial_options,
)

#: The columns of the printed table: (heading, key in the metrics, format).
_COLUMNS = [
    ("fitness", "fitness", "{:.2f}"),
    ("gait", "gait", "{}"),
    ("dir °", "direction_deg", "{:.1f}"),
    ("loop r", "loop_radius_m", "{:.3f}"),
    ("turns", "loop_turns", "{:.1f}"),
    ("tracks", "tracks", "{}"),
    ("angle °", "track_angle_deg", "{:.1f}"),
]


@click.command()
@genotype_options
@click.option(
    "--from",
    "from_dir",
    type=click.Path(file_okay=False, path_type=Path),
    metavar="DIR",
    help="An experiment directory: analyse every best-of-run (figures and JSON go into DIR).",
)
@click.option(
    "--run",
    "run_key",
    metavar="RUN_KEY",
    help="With --from: this run only (e.g. run-00); DIR/gait-analysis.json is left as it is.",
)
@trial_options
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    metavar="DIR",
    help="Where the figures and gait-analysis.json of a genotype go  [default: ./analysis]",
)
@click.option("--json", "as_json", is_flag=True, help="Print the analysis as JSON.")
@click.option(
    "--force", is_flag=True, help="Replace an --out gait-analysis.json of something else."
)
def analyze(
    program,
    horizontal,
    vertical,
    from_dir,
    run_key,
    segments,
    config_path,
    sets,
    out,
    as_json,
    force,
) -> None:
    """Measure gaits as the paper's Figure 3 does: the central segment's loop around the
    centre of mass, the ground-contact tracks and their angle to the direction of travel.

    Give a genotype (figures and gait-analysis.json go into --out) or an experiment
    directory with --from (every best-of-run; the results go into DIR)."""
    if genotype_given(program, horizontal, vertical) == (from_dir is not None):
        raise click.UsageError("give one of --program, --horizontal/--vertical, --from DIR")
    if run_key is not None and from_dir is None:
        raise click.UsageError("--run names a run of --from DIR: give --from too")
    if from_dir is not None:
        if segments is not None or config_path is not None or out is not None or sets:
            raise click.UsageError(
                "--from analyses with the experiment's own config and damage, into DIR: "
                "drop --segments, --config, --set and --out"
            )
        from snakebot.report.gait import analyze_experiment
        from snakebot.store.directory import ExperimentDir

        with ExperimentDir.open(from_dir) as exp:
            analysis = analyze_experiment(exp, run_key)
        where = from_dir
        rows = {run["run"]: run for run in analysis["runs"]}
    else:
        analysis = _analyze_genotype(
            program, horizontal, vertical, segments, config_path, sets, out, force
        )
        where = out or Path("analysis")
        rows = {analysis["name"]: analysis}
    if as_json:
        click.echo(json.dumps(analysis, indent=2))
        return
    _print_table(rows, "run" if from_dir is not None else "name")
    if from_dir is not None:
        click.echo(analysis["summary"])
    click.echo(f"results: {where}  (gait-analysis.json, figures: {_figure_dir(where, from_dir)})")


def _analyze_genotype(
    program, horizontal, vertical, segments, config_path, sets, out, force
) -> dict[str, Any]:
    from snakebot.analysis.gait import analyze_recording
    from snakebot.errors import ConfigError, StoreError
    from snakebot.fidelity import full_fidelity
    from snakebot.gp import angle_tables, recorded_trial
    from snakebot.physics import physics_settings
    from snakebot.report.gait import ANALYSIS_NAME
    from snakebot.store.database import DB_NAME
    from snakebot.store.files import dump_json, write_atomic

    out_dir = out or Path("analysis")
    if (out_dir / DB_NAME).exists():
        raise ConfigError(
            f"{out_dir} is an experiment directory: analyse its runs with --from {out_dir}, or "
            "give the genotype's analysis another --out"
        )
    # A genotype's analysis names its source; an experiment's (or anything else) does not.
    check_output(
        out_dir / ANALYSIS_NAME,
        force,
        lambda p: json_with(p, "source"),
        "the gait analysis of a genotype",
    )
    from snakebot.experiments.configs import resolve_config

    config = resolve_config(config_path, None, False, {}, sets)
    physics = config.physics
    genotype = genotype_from(program, horizontal, vertical, config)
    segments = parse_segments(segments, physics)
    tables = angle_tables(genotype, physics)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StoreError(f"cannot create {out_dir}: {exc.strerror}") from None
    # what an experiment with this config records of it, as `analyze --from` shows a run
    trial = recorded_trial(full_fidelity(config), *tables, segments)
    result = trial.result
    name = Path(program).stem if program is not None else "gait"
    metrics = analyze_recording(
        trial.recording.trajectory,
        trial.recording.ground_contacts,
        physics=physics,
        fitness=result.fitness,
        displacement_m=result.displacement_m,
        direction_deg=result.direction_deg,
        gait=trial.gait,
        out_dir=out_dir,
        name=name,
        damaged=segments,
    )
    analysis = {
        **metrics,
        "valid": result.valid,
        "source": {
            "horizontal": genotype.horizontal_sexpr(),
            "vertical": genotype.vertical_sexpr(),
        },
        "physics": physics_settings(physics),
    }
    write_atomic(out_dir / ANALYSIS_NAME, dump_json(analysis))
    return analysis


def _print_table(rows: dict[str, dict[str, Any]], first: str) -> None:
    from rich import box
    from rich.console import Console
    from rich.table import Table

    table = Table(
        title="Gait analysis (paper Fig. 3)",
        box=box.SIMPLE_HEAD,
        padding=(0, 1),
        collapse_padding=True,
        pad_edge=False,
    )
    table.add_column(first, no_wrap=True)
    for heading, _key, _fmt in _COLUMNS:
        if heading == "gait":
            table.add_column(heading, no_wrap=True, min_width=len("sidewinding"))
        else:
            table.add_column(heading, justify="right")
    for label, metrics in rows.items():
        cells = [label]
        for _heading, key, fmt in _COLUMNS:
            value = metrics.get(key)
            cells.append("-" if value is None else fmt.format(value))
        table.add_row(*cells)
    console = Console()
    console.print(table)
    console.print(
        "dir: direction of travel from the body axis; loop r: radius (m) of the central "
        "segment's loop around the centre of mass; angle: contact tracks to the travel"
    )


def _figure_dir(where: Path, from_dir: Path | None) -> Path:
    return where / "figures" / "gait" if from_dir is not None else where
