"""`snakegp simulate`: one trial of a serpenoid gait or a genotype."""

from __future__ import annotations

import json

import click

from snakebot.errors import ConfigError
from snakegp.options import (
    genotype_from,
    genotype_options,
    parse_floats,
    parse_segments,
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
@click.option(
    "--check-fidelity",
    is_flag=True,
    help="Also measure the fitness at the reference (dWorldStep at 1.25 ms, the mean of four "
    "headings): a fitness that keeps less than 80% there is an artefact of the simulator.",
)
@click.option(
    "--engine",
    type=click.Choice(["ode", "mujoco"]),
    default="ode",
    show_default=True,
    help="The engine of the trials: the ODE core, or the same body in MuJoCo (a second "
    "opinion; pip install 'snakegp[mujoco]').",
)
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def simulate(
    serpenoid,
    horizontal,
    vertical,
    program,
    segments,
    config_path,
    sets,
    check_fidelity,
    engine,
    as_json,
) -> None:
    """Simulate a gait and print fitness, displacement, direction and gait class.

    The fitness is measured as an experiment with the config measures it (its
    physics, and the mean of its fidelity.trials headings), so the config.yaml
    of an experiment recomputes a recorded fitness exactly."""
    from snakebot.experiments.configs import resolve_config
    from snakebot.fidelity import (
        ARTEFACT_KEEP,
        full_fidelity,
        is_artefact,
        reference_check,
        with_engine,
    )
    from snakebot.physics import physics_settings, serpenoid_tables

    config = resolve_config(config_path, None, False, {}, sets)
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
    if check_fidelity and engine != "ode":
        raise ConfigError("--check-fidelity measures ODE's reference: give it without --engine")
    from snakebot.gp import angle_tables, recorded_trial

    source: dict[str, object]
    if serpenoid is not None:
        params = parse_floats(serpenoid, 5, "--serpenoid")
        a, b, omega, phase, offset = params
        pitch, yaw = serpenoid_tables(a, b, omega, phase, offset, physics)
        source = {"serpenoid": list(params)}
    else:
        genotype = genotype_from(program, horizontal, vertical, config)
        pitch, yaw = angle_tables(genotype, physics)
        source = {"horizontal": genotype.horizontal_sexpr(), "vertical": genotype.vertical_sexpr()}
    segments = parse_segments(segments, physics)
    full = with_engine(full_fidelity(config), engine)
    if engine == "mujoco":
        from snakebot import mujoco_engine

        mujoco_engine.require()  # a one-line error naming how to install it, before any trial
    trial = recorded_trial(full, pitch, yaw, segments)
    result, gait = trial.result, trial.gait
    settings = physics_settings(physics)
    out: dict[str, object] = {
        "fitness": result.fitness,
        "displacement_m": result.displacement_m,
        "direction_deg": result.direction_deg,
        "gait": gait,
        "direction_class": result.direction_class,
        "valid": result.valid,
        "reason": result.reason,
        "damaged": list(segments),
        "source": source,
        "physics": settings,
        "fidelity": full.describe(),
    }
    if engine == "mujoco":
        out["engine"] = {"name": "mujoco", "version": mujoco_engine.version()}
    if check_fidelity:
        check = reference_check(physics, pitch, yaw, segments, full.fitness)
        out["reference"] = {
            **check.fidelity.describe(),
            "fitness": check.result.fitness,
            "valid": check.result.valid,
            "trials": [t.fitness for t in check.trials],
            "keeps": check.keeps(result.fitness),
        }
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    status = "valid" if result.valid else f"INVALID ({result.reason})"
    click.echo(f"fitness        {result.fitness:.3f}")
    click.echo(f"displacement   {result.displacement_m:.4f} m")
    click.echo(f"direction      {result.direction_deg:.1f} deg from the body axis")
    click.echo(f"gait           {gait} (moving {result.direction_class})")
    click.echo(f"trial          {status}")
    if segments:
        click.echo(f"damaged        {', '.join(map(str, segments))}")
    if engine == "mujoco":
        click.echo(
            f"physics        MuJoCo {mujoco_engine.version()}, "
            f"{1000 * mujoco_engine.TIMESTEP_S:g} ms steps, rolling friction condim "
            f"{6 if physics.rolling_model != 'none' else 3}"
        )
    else:
        click.echo(
            f"physics        {physics.solver}, {physics.substeps} substeps of "
            f"{1000 * physics.control_dt / physics.substeps:g} ms, rolling "
            f"{physics.rolling_model}, ODE {settings['ode_version']}"
        )
    if full.trials > 1:
        click.echo(
            f"fidelity       {full.aggregate} of {full.trials} trials at headings "
            f"{', '.join(f'{h:g}' for h in full.headings_deg)} deg"
        )
    if check_fidelity:
        ref_out = out["reference"]
        assert isinstance(ref_out, dict)
        keeps = ref_out["keeps"]
        verdict = (
            ""
            if keeps is None
            else (
                f", keeps {keeps:.0%}"
                + (f" (an artefact: < {ARTEFACT_KEEP:.0%})" if is_artefact(keeps) else "")
            )
        )
        click.echo(
            f"reference      {ref_out['fitness']:.3f} (dWorldStep 1.25 ms, mean of "
            f"{', '.join(f'{f:.1f}' for f in ref_out['trials'])}){verdict}"
        )
