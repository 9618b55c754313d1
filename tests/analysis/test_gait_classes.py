"""Gait classes that mean what they say: sidewinding is a lateral travelling wave with
parallel contact tracks, not any motion across the body axis."""

from __future__ import annotations

import pytest

from snakebot.analysis.gait_class import GAIT_CLASSES, classify_gait, time_varying
from snakebot.config import PhysicsConfig
from snakebot.gp import angle_tables, genotype_from_sexprs
from snakebot.physics import REFERENCE_SERPENOID, record, serpenoid_tables

PHYSICS = PhysicsConfig()


def gait(pitch, yaw, physics: PhysicsConfig = PHYSICS) -> tuple[str, str]:
    rec = record(pitch, yaw, physics)
    r = rec.result
    cls = classify_gait(
        rec.trajectory,
        rec.ground_contacts,
        r.direction_deg,
        r.displacement_m,
        time_varying(pitch, yaw),
    )
    assert cls in GAIT_CLASSES
    return cls, r.direction_class


def program(horizontal: str, vertical: str):
    return angle_tables(genotype_from_sexprs(horizontal, vertical), PHYSICS)


def test_the_reference_serpenoid_is_sidewinding():
    assert gait(*serpenoid_tables(*REFERENCE_SERPENOID, PHYSICS)) == ("sidewinding", "lateral")


def test_a_time_constant_program_is_not_sidewinding():
    tables = program("(sin 0.5)", "(* 0.7 segment_id)")  # one posture held all trial
    assert not time_varying(*tables)
    cls, direction = gait(*tables)
    assert direction == "lateral" and cls == "other"


ROWS_5MS = PhysicsConfig(rolling_model="rows", substeps=10)  # the earlier default


def test_a_rigid_arc_vibrating_in_phase_is_not_sidewinding():
    # Every joint in phase at about 3 Hz. Under the earlier physics (rows, 5 ms) the arc
    # slid sideways fast and without tracks (an artefact the fidelity study found).
    genotype = genotype_from_sexprs("(/ (cos time) 1.1)", "(cos (- time 1.5708))")
    tables = angle_tables(genotype, ROWS_5MS)
    assert time_varying(*tables)
    cls, direction = gait(*tables, physics=ROWS_5MS)
    assert direction == "lateral" and cls == "other"
    assert gait(*program("(/ (cos time) 1.1)", "(cos (- time 1.5708))"))[0] != "sidewinding"


def test_a_flat_lateral_wave_is_not_sidewinding():
    cls, _direction = gait(*serpenoid_tables(0.5, 0.0, 0.31416, 0.7, 0.0, PHYSICS))
    assert cls != "sidewinding"  # it barely moves, and lays no parallel tracks


@pytest.mark.parametrize("displacement", [0.0, 0.01])
def test_barely_moving_is_stationary(displacement):
    rec = record(*serpenoid_tables(*REFERENCE_SERPENOID, PHYSICS), PHYSICS)
    assert classify_gait(rec.trajectory, rec.ground_contacts, 85.0, displacement, True) == (
        "stationary"
    )


def test_the_headline_counts_these_classes(smoke_experiment):
    import json

    summary = json.loads((smoke_experiment / "summary.json").read_text())
    finished = [r for r in summary["runs"] if "gait" in r]
    assert sum(summary["gaits"].values()) == len(finished) == summary["finished_runs"]
    assert summary["sidewinding_runs"] == summary["gaits"]["sidewinding"]
    assert summary["summary"] == (
        f"sidewinding emerged in {summary['gaits']['sidewinding']} of {len(finished)} runs"
    )
