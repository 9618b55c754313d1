"""`snakegp simulate`: one trial of a serpenoid gait or a genotype."""

from __future__ import annotations

import json

import click

from snakebot.config import ExperimentConfig, load_config
from snakebot.physics import physics_settings, serpenoid_tables
from snakebot.physics import simulate as run_trial
from snakegp.options import (
    genotype_from,
    genotype_options,
    parse_floats,
    parse_int_list,
    trial_options,
)


@click.command()
@click.option(
    "--serpenoid",
    metavar="A,B,OMEGA,PHASE,OFFSET",
    help="yaw = A sin(OMEGA t + PHASE j), pitch = B sin(OMEGA t + PHASE j + OFFSET).",
)
@genotype_options
@trial_options
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def simulate(serpenoid, horizontal, vertical, program, damaged, config_path, as_json) -> None:
    """Simulate one trial and print fitness, displacement, direction and gait class."""
    config = load_config(ExperimentConfig, config_path)
    physics = config.physics
    chosen = [
        serpenoid is not None,
        horizontal is not None or vertical is not None,
        program is not None,
    ]
    if sum(chosen) != 1:
        raise click.UsageError(
            "give exactly one of --serpenoid, --horizontal/--vertical, --program"
        )
    source: dict[str, object]
    if serpenoid is not None:
        params = parse_floats(serpenoid, 5, "--serpenoid")
        a, b, omega, phase, offset = params
        pitch, yaw = serpenoid_tables(a, b, omega, phase, offset, physics)
        source = {"serpenoid": list(params)}
    else:
        from snakebot.gp import angle_tables

        genotype = genotype_from(program, horizontal, vertical)
        pitch, yaw = angle_tables(genotype, physics)
        source = {"horizontal": genotype.horizontal_sexpr(), "vertical": genotype.vertical_sexpr()}
    segments = parse_int_list(damaged, "--damaged")
    result = run_trial(pitch, yaw, physics, segments)
    settings = physics_settings(physics)
    out = {
        "fitness": result.fitness,
        "displacement_m": result.displacement_m,
        "direction_deg": result.direction_deg,
        "gait": result.gait,
        "valid": result.valid,
        "reason": result.reason,
        "damaged": list(segments),
        "source": source,
        "physics": settings,
    }
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    status = "valid" if result.valid else f"INVALID ({result.reason})"
    click.echo(f"fitness        {result.fitness:.3f}")
    click.echo(f"displacement   {result.displacement_m:.4f} m")
    click.echo(f"direction      {result.direction_deg:.1f} deg from the body axis")
    click.echo(f"gait           {result.gait}")
    click.echo(f"trial          {status}")
    if segments:
        click.echo(f"damaged        {', '.join(map(str, segments))}")
    click.echo(
        f"physics        {physics.solver}, {physics.substeps} substeps of "
        f"{1000 * physics.control_dt / physics.substeps:g} ms, "
        f"{physics.iterations} iterations, ODE {settings['ode_version']}"
    )
