"""A fitness of one's own (evolution.fitness): the default changes nothing, velocity_along
is a function of a trial's measures, the trials keep those measures, and a recorded
fitness is recomputed from them bit for bit."""

from __future__ import annotations

import math
import sqlite3

import pytest
from platform_helpers import SMOKE, one_line_error, run

import snakebot
from snakebot.config import ExperimentConfig, load_config
from snakebot.fidelity import full_fidelity, screen_fidelity
from snakebot.measures import Measures, velocity_along
from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables, simulate

ONE_TRIAL = [
    "--set",
    "fidelity.trials=1",
    "--set",
    "runs=1",
    "--set",
    "evolution.max_generations=1",
    "--workers",
    "1",
    "--quiet",
]


def smoke(**evolution):
    return load_config(ExperimentConfig, SMOKE, {"evolution": evolution} if evolution else {})


def test_the_default_is_the_distance_and_keeps_every_cache_key():
    default, named = full_fidelity(smoke()), full_fidelity(smoke(fitness="distance"))
    assert default.fitness is None and named == default
    assert named.cache_salt(()) == default.cache_salt(())
    along = smoke(fitness={"name": "velocity_along", "params": {"heading_deg": 90}})
    other = smoke(fitness={"name": "velocity_along", "params": {"heading_deg": 0}})
    salts = {full_fidelity(c).cache_salt(()) for c in (smoke(), along, other)}
    assert len(salts) == 3  # the fitness's name and parameters are in the keys
    assert b"velocity_along" in full_fidelity(along).cache_salt(())


def test_velocity_along_is_the_cores_displacement_over_the_trial_time(physics):
    config = smoke(fitness="velocity_along")
    pitch, yaw = serpenoid_tables(*REFERENCE_SERPENOID, config.physics)
    raw = simulate(pitch, yaw, config.physics)
    duration = config.physics.control_steps * config.physics.control_dt
    fidelity = screen_fidelity(config)
    assert fidelity is not None
    one = config.physics
    screened = simulate(pitch, yaw, fidelity.physics)
    from snakebot.fidelity import measure

    (result,) = measure(fidelity, pitch[None], yaw[None], ())
    assert result.fitness == screened.dx / duration  # heading 0: bit for bit
    assert raw.dx != 0 and one.initial_heading == 0
    sideways = Measures(raw.dx, raw.dy, raw.displacement_m, raw.direction_deg, duration, 1.5)
    assert velocity_along(sideways, heading_deg=90) == pytest.approx(raw.dy / duration)


def test_an_experiment_keeps_the_measures_and_its_fitness_is_recomputed_from_them(tmp_path):
    out = tmp_path / "v"
    value = "{name: velocity_along, params: {heading_deg: 90}}"
    result = run(
        "evolve", "--config", SMOKE, "--out", out, "--set", f"evolution.fitness={value}", *ONE_TRIAL
    )
    assert result.exit_code == 0, result.output
    config = load_config(ExperimentConfig, out / "config.yaml")
    duration = config.physics.control_steps * config.physics.control_dt
    db = sqlite3.connect(out / "store.sqlite")
    try:
        rows = db.execute(
            "SELECT fitness, valid, dx, dy, displacement_m, direction_deg FROM v_trials"
        ).fetchall()
        best = db.execute("SELECT best_fitness FROM runs").fetchone()[0]
    finally:
        db.close()
    assert rows
    for fitness, valid, dx, dy, displacement, direction in rows:
        measures = Measures(dx, dy, displacement, direction, duration, 1.5)
        assert fitness == (velocity_along(measures, heading_deg=90) if valid else 0.0)
    # and the library's front door measures what the store recorded, bit for bit
    assert snakebot.measure(out / "best" / "run-00.xml", out) == best
    assert not math.isclose(best, 0.0)


def test_a_fitness_of_ones_own_end_to_end_and_checked_at_every_call(lab, tmp_path):
    value = f"{{name: '{lab}:forward', params: {{scale: 2.0}}}}"
    good = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        tmp_path / "f",
        "--set",
        f"evolution.fitness={value}",
        *ONE_TRIAL,
    )
    assert good.exit_code == 0, good.output
    bad = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        tmp_path / "b",
        "--set",
        f"evolution.fitness={lab}:broken",
        *ONE_TRIAL,
    )
    one_line_error(bad, f"evolution.fitness ({lab}:broken) returned nan, not a finite number")


@pytest.mark.parametrize(
    "value, fragment",
    [
        ("{name: distance, params: {x: 1}}", "distance takes no parameters"),
        ("{name: velocity_along, params: {heading: 1}}", "has no parameter 'heading'"),
        ("nowhere_at_all:fn", "cannot import module 'nowhere_at_all'"),
    ],
)
def test_a_wrong_fitness_is_one_line_before_anything_is_made(tmp_path, value, fragment):
    out = tmp_path / "x"
    result = run(
        "evolve", "--config", SMOKE, "--out", out, "--set", f"evolution.fitness={value}", *ONE_TRIAL
    )
    one_line_error(result, "evolution.fitness", fragment)
    assert not out.exists()


def test_the_reference_check_measures_the_experiments_own_fitness(tmp_path):
    out = tmp_path / "v"
    value = "{name: velocity_along, params: {heading_deg: 90}}"
    made = run(
        "evolve", "--config", SMOKE, "--out", out, "--set", f"evolution.fitness={value}", *ONE_TRIAL
    )
    assert made.exit_code == 0, made.output
    checked = run(
        "simulate",
        "--program",
        out / "best" / "run-00.xml",
        "--config",
        out / "config.yaml",
        "--check-fidelity",
        "--json",
    )
    assert checked.exit_code == 0, checked.output
    import json

    from snakebot.fidelity import reference_fidelity
    from snakebot.gp import load_genotype, measure_genotype
    from snakebot.measures import fitness_choice

    config = load_config(ExperimentConfig, out / "config.yaml")
    genotype = load_genotype(out / "best" / "run-00.xml")
    own = reference_fidelity(config.physics, fitness=fitness_choice(config.evolution.fitness))
    distance = reference_fidelity(config.physics)
    reported = json.loads(checked.stdout)["reference"]["fitness"]
    assert reported == measure_genotype(own, genotype).fitness  # m/s sideways, as recorded
    assert reported != measure_genotype(distance, genotype).fitness
