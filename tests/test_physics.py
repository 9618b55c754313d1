"""Physical behaviour of the simulated Snakebot."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from snakebot.config import PhysicsConfig
from snakebot.physics import record, serpenoid_tables, simulate, simulate_batch


def test_zero_gait_stays_put(physics):
    zero = np.zeros((180, 14))
    result = simulate(zero, zero, physics)
    assert result.valid
    assert result.fitness < 2
    assert result.displacement_m < 0.01
    assert result.direction_class == "stationary"


def test_reference_gait_sidewinds(physics, reference_tables):
    result = simulate(*reference_tables, physics)
    assert result.valid, result.reason
    assert result.fitness >= 60
    assert result.direction_deg >= 60, "motion must be predominantly perpendicular to the body"
    assert result.direction_class == "lateral"


def test_flat_lateral_wave_without_lift_barely_moves(physics):
    # With rolling friction the spheres are no wheels: a flat wave is a poor gait.
    pitch, yaw = serpenoid_tables(0.5, 0.0, 0.31416, 0.7, 0.0, physics)
    flat = simulate(pitch, yaw, physics)
    assert flat.valid
    assert flat.fitness < 20


def test_damage_reduces_motion(physics, reference_tables):
    healthy = simulate(*reference_tables, physics).fitness
    damaged = [
        simulate(*reference_tables, physics, d).fitness for d in [(3, 7, 11), (1, 4, 7, 10, 13)]
    ]
    assert all(d < healthy for d in damaged)
    everything = simulate(*reference_tables, physics, range(14))
    assert everything.fitness < 2


def test_limits_hold_when_targets_exceed_them(physics):
    # Desired angles far beyond the limit are clamped; the stops hold.
    t = np.arange(180)[:, None] * np.ones((1, 14))
    pitch = 3.0 * np.sign(np.sin(0.2 * t))
    yaw = 3.0 * np.sign(np.cos(0.2 * t))
    rec = record(np.ascontiguousarray(pitch), np.ascontiguousarray(yaw), physics)
    assert rec.result.valid
    tolerance = 0.1  # rad: ODE stops are soft (stop ERP 0.2) and bang-bang targets hit them hard
    assert np.max(np.abs(rec.joint_angles)) <= physics.angle_limit + tolerance
    assert np.max(np.abs(rec.joint_angles)) >= physics.angle_limit - 0.1  # it does reach them


def test_servo_follows_target_but_limp_joint_does_not(physics):
    # Only joint 12 is asked to move (yaw and pitch waves); all others hold zero. (A joint
    # in the middle could not: 1 N m cannot drag half the body against friction mu = 1.)
    t = np.arange(180, dtype=float)
    yaw = np.zeros((180, 14))
    pitch = np.zeros((180, 14))
    yaw[:, 12] = 0.5 * np.sin(0.2 * t)
    pitch[:, 12] = 0.3 * np.sin(0.2 * t)
    for axis, target in ((1, yaw[:, 12]), (0, pitch[:, 12])):
        healthy = record(pitch, yaw, physics).joint_angles[1:, 12, axis]
        limp = record(pitch, yaw, physics, damaged=[12]).joint_angles[1:, 12, axis]
        assert np.mean(np.abs(healthy - target)) < 0.1
        assert np.corrcoef(healthy, target)[0, 1] > 0.95
        assert np.mean(np.abs(limp - target)) > 0.5 * np.mean(np.abs(target))
        assert np.max(np.abs(limp)) < 0.5 * np.max(np.abs(target))


def test_trajectory_starts_straight_on_the_ground(physics, reference_tables):
    rec = record(*reference_tables, physics)
    start = rec.trajectory[0]
    assert np.allclose(start[:, 2], physics.radius)
    assert np.allclose(np.diff(start[:, 0]), 2 * physics.radius)
    com_shift = rec.trajectory[-1].mean(axis=0) - start.mean(axis=0)
    assert np.hypot(*com_shift[:2]) == pytest.approx(rec.result.displacement_m)
    assert rec.ground_contacts.any(axis=1)[1:].all()  # something touches the ground each step


def test_explosion_and_pulled_apart_joints_are_invalid(physics, reference_tables):
    slow = dataclasses.replace(physics, max_speed=1e-3)
    result = simulate(*reference_tables, slow)
    assert not result.valid and "exploded" in result.reason and result.fitness == 0
    tight = dataclasses.replace(physics, max_joint_gap=1e-15)
    result = simulate(*reference_tables, tight)
    assert not result.valid and "pulled apart" in result.reason and result.fitness == 0


def test_quickstep_is_reproducible_after_other_trials(physics, reference_tables):
    quick = dataclasses.replace(physics, solver="quickstep", substeps=5)
    first = simulate(*reference_tables, quick)
    rng = np.random.default_rng(1)
    noise = [np.ascontiguousarray(rng.uniform(-0.7, 0.7, (180, 14))) for _ in range(2)]
    simulate(*noise, quick)
    again = simulate(*reference_tables, quick)
    assert first == again


SCRIPT = """
import json, sys
import numpy as np
from snakebot.config import PhysicsConfig
from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables, simulate
solver = sys.argv[1]
physics = PhysicsConfig(solver=solver, substeps=5)
rng = np.random.default_rng(7)
tables = [serpenoid_tables(*REFERENCE_SERPENOID, physics)]
tables.append(tuple(np.ascontiguousarray(rng.uniform(-0.8, 0.8, (180, 14))) for _ in range(2)))
order = list(range(len(tables)))[:: int(sys.argv[2])]
out = {i: simulate(*tables[i], physics).fitness.hex() for i in order}
print(json.dumps(out, sort_keys=True))
"""


@pytest.mark.parametrize("solver", ["step", "quickstep"])
def test_two_processes_give_identical_bytes(solver):
    outputs = [
        json.loads(
            subprocess.run(
                [sys.executable, "-c", SCRIPT, solver, order],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
        )
        for order in ("1", "-1")  # the second process runs the trials in reverse order
    ]
    assert outputs[0] == outputs[1]
    assert len(outputs[0]) == 2


def test_batch_equals_singles(physics, reference_tables):
    pitch, yaw = reference_tables
    pitches = np.stack([pitch, 0.5 * pitch])
    yaws = np.stack([yaw, 0.5 * yaw])
    batch = simulate_batch(pitches, yaws, physics)
    assert batch[0] == simulate(pitch, yaw, physics)
    assert batch[1] == simulate(pitches[1], yaws[1], physics)


def test_physics_config_is_hashable_and_scale_free_enough():
    small = PhysicsConfig()
    assert hash(small) == hash(PhysicsConfig())
