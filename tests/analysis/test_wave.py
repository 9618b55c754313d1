"""The travelling-wave measure of a gait (snakebot.analysis.wave), on gaits whose answer
is known by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from snakebot.analysis.wave import travelling_wave
from snakebot.config import PhysicsConfig
from snakebot.gp import angle_tables, genotype_from_sexprs
from snakebot.physics import serpenoid_tables


def _wave(horizontal: str, vertical: str):
    return travelling_wave(
        *angle_tables(genotype_from_sexprs(horizontal, vertical), PhysicsConfig())
    )


def test_the_reference_serpenoid_is_a_travelling_wave_of_its_phase_step():
    wave = travelling_wave(*serpenoid_tables(0.5, 0.25, 0.31416, 0.7, 1.5708, PhysicsConfig()))
    assert wave.travelling
    assert wave.phase_step_rad == pytest.approx(0.7, abs=1e-6)
    assert wave.period_steps == pytest.approx(20.0)  # 2 pi / 0.31416
    assert wave.coherence == pytest.approx(1.0)


def test_a_wave_running_the_other_way_has_a_negative_step():
    wave = _wave("(sin (- time segment_id))", "0.1")
    assert wave.travelling and wave.phase_step_rad == pytest.approx(-1.0, abs=0.01)


@pytest.mark.parametrize(
    ("horizontal", "vertical", "why"),
    [
        ("(sin time)", "(cos time)", "an in-phase arc: every joint the same"),
        ("(* (sin time) (sin segment_id))", "0.1", "a standing wave"),
        ("(sin (* segment_id 3.1416))", "(sin time)", "varies along the body, not in time"),
        ("(sin (+ time (* 0.1 segment_id)))", "0.1", "1.3 rad over the body: under a quarter"),
        ("0.5", "(sin segment_id)", "a fixed posture"),
    ],
)
def test_what_is_no_travelling_wave(horizontal, vertical, why):
    assert not _wave(horizontal, vertical).travelling, why


def test_a_fixed_posture_has_no_period():
    wave = travelling_wave(np.full((180, 14), 0.3), np.zeros((180, 14)))
    assert not wave.travelling and not wave.varies_along_body
    assert wave.as_dict()["period_steps"] is None and wave.table == ""
    assert math.isnan(wave.phase_step_rad)
