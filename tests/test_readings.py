"""The readings of the paper that are config keys (docs/fidelity.md): what a damaged
joint does, the unit of ``time``, and how desired angles are brought within the stops.
Each is tested for what it means physically, and for being part of every cache key."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from click.testing import CliRunner
from snakegp.main import main

from snakebot.config import ExperimentConfig, PhysicsConfig, from_mapping
from snakebot.errors import ConfigError
from snakebot.fidelity import Fidelity, full_fidelity
from snakebot.gp import angle_tables, genotype_from_sexprs
from snakebot.physics import record, serpenoid_tables

#: Every joint driven hard: the damaged joint 7 carries the load of a moving body.
DAMAGED = 7


def _damaged_angles(mode: str) -> np.ndarray:
    physics = PhysicsConfig(solver="step", substeps=20, damage_mode=mode)
    pitch, yaw = serpenoid_tables(0.5, 0.25, 0.31416, 0.7, 1.5708, physics)
    recording = record(pitch, yaw, physics, [DAMAGED])
    assert recording.result.valid
    return recording.joint_angles[:, DAMAGED, :]


def test_a_limp_joint_moves_under_load():
    assert np.abs(_damaged_angles("limp")).max() > 0.3  # it swings to its stops


def test_a_locked_joint_does_not_move_under_load():
    assert np.abs(_damaged_angles("locked")).max() < 1e-6


def test_a_held_joint_stays_near_zero_by_its_servo():
    angles = np.abs(_damaged_angles("held"))
    assert angles.max() < 0.1  # the servo's lag under load, far from the limp swing
    assert angles.max() > 1e-6  # a servo, not a rigid joint


def test_damage_modes_differ_only_on_a_damaged_body():
    physics = PhysicsConfig(solver="step", substeps=10)
    pitch, yaw = serpenoid_tables(0.5, 0.25, 0.31416, 0.7, 1.5708, physics)
    healthy = {
        m: record(pitch, yaw, dataclasses.replace(physics, damage_mode=m)).result
        for m in ("limp", "held", "locked")
    }
    assert healthy["limp"] == healthy["held"] == healthy["locked"]


def _tables(horizontal: str, vertical: str, **physics: object) -> tuple[np.ndarray, np.ndarray]:
    return angle_tables(genotype_from_sexprs(horizontal, vertical), PhysicsConfig(**physics))  # type: ignore[arg-type]


def test_time_in_steps_is_the_control_step_index():
    pitch, _ = _tables("(sin time)", "0.1")
    expected = np.sin(np.arange(180.0))
    np.testing.assert_array_equal(pitch[:, 3], np.clip(expected, -math.pi / 4, math.pi / 4))


def test_time_in_seconds_is_the_step_times_the_control_period():
    pitch, _ = _tables("(* 0.1 time)", "0.1", time_unit="second")
    seconds = 0.05 * np.arange(180.0)
    np.testing.assert_allclose(pitch[:, 0], np.minimum(0.1 * seconds, math.pi / 4), rtol=1e-15)

    def sign_changes(table: np.ndarray) -> int:
        return int(np.count_nonzero(np.diff(np.sign(table[1:, 0])) != 0))  # after sin(0) = 0

    in_steps, _ = _tables("(sin time)", "0.1")
    in_seconds, _ = _tables("(sin time)", "0.1", time_unit="second")
    built, _ = _tables("(sin (* 3.1416 (* 2 time)))", "0.1", time_unit="second")
    assert sign_changes(in_steps) == 56  # 3.2 Hz: a half period every 3.1 steps
    assert sign_changes(in_seconds) == 2  # 0.16 Hz: 9 s hold 1.4 periods
    assert sign_changes(built) == 17  # 1 Hz needs a built frequency


def test_tanh_saturation_keeps_small_angles_and_never_reaches_the_stops():
    limit = math.pi / 4
    clamp, _ = _tables("(* 3.1416 (sin time))", "0.1")
    smooth, _ = _tables("(* 3.1416 (sin time))", "0.1", angle_saturation="tanh")
    raw = 3.1416 * np.sin(np.arange(180.0))
    np.testing.assert_allclose(smooth[:, 0], limit * np.tanh(raw / limit), rtol=1e-15)
    assert np.abs(smooth).max() < limit
    assert np.abs(clamp).max() == limit  # a clamp makes a square wave
    small, _ = _tables("(* 0.1 (* 0.1 (sin time)))", "0.1", angle_saturation="tanh")
    np.testing.assert_allclose(small[:, 0], 0.01 * np.sin(np.arange(180.0)), rtol=1e-4)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("damage_mode", "locked"),
        ("damage_mode", "held"),
        ("time_unit", "second"),
        ("angle_saturation", "tanh"),
    ],
)
def test_every_reading_is_in_the_cache_key(key, value):
    default = Fidelity("full", PhysicsConfig())
    other = Fidelity("full", dataclasses.replace(PhysicsConfig(), **{key: value}))
    assert default.cache_salt((7,)) != other.cache_salt((7,))
    assert key not in default.cache_salt((7,)).decode()  # today's keys are unchanged


@pytest.mark.parametrize("key", ["damage_mode", "time_unit", "angle_saturation"])
def test_a_bad_reading_is_refused_naming_its_key(key):
    with pytest.raises(ConfigError, match=f"physics.{key}"):
        from_mapping(ExperimentConfig, {"physics": {key: "sideways"}})


def test_the_readings_reach_a_measured_fitness_through_the_cli():
    runner = CliRunner()
    program = ["--horizontal", "(* 3.1416 (sin (+ time segment_id)))", "--vertical", "(sin time)"]
    results = {}
    for setting in [
        "physics.angle_saturation=clamp",
        "physics.angle_saturation=tanh",
        "physics.time_unit=second",
    ]:
        out = runner.invoke(main, ["simulate", *program, "--set", setting, "--json"])
        assert out.exit_code == 0, out.output
        import json

        results[setting] = json.loads(out.output)["fitness"]
    assert len(set(results.values())) == 3
    assert full_fidelity(ExperimentConfig()).physics.damage_mode == "limp"
