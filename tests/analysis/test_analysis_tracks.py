"""Ground-contact tracks: synthetic cases with a known answer, and the real gaits."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from snakebot.analysis.tracks import (
    contact_track_angle,
    contact_tracks,
    mean_track_angle,
    segment_spacing,
)
from snakebot.physics import REFERENCE_SERPENOID, record, serpenoid_tables

SPACING = 0.1  # metres between neighbouring segment centres in the synthetic bodies


def _laid_track(
    segments: int = 6,
    steps: int = 20,
    theta_deg: float = 20.0,
    travel: tuple[float, float] = (0.0, 0.02),
    every: int = 2,
    stance: int = 4,
    slide: float = 0.0,
    bend_deg: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """A body that lays itself down one segment after the other while moving.

    The body keeps its shape (segments ``SPACING`` apart, starting along
    ``theta_deg`` and turning by ``bend_deg`` per segment) and moves by ``travel``
    metres per step, except that segment s touches the ground at step
    ``1 + every * s`` for ``stance`` steps, where it stays put (or moves on by
    ``slide`` metres per step along x).
    """
    heading = np.radians(theta_deg + bend_deg * np.arange(segments))
    links = SPACING * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    shape = np.concatenate([[[0.0, 0.0]], np.cumsum(links[:-1], axis=0)])
    move = np.asarray(travel)
    traj = np.zeros((steps, segments, 3))
    contacts = np.zeros((steps, segments), dtype=bool)
    for t in range(steps):
        traj[t, :, :2] = shape + move * t
    for s in range(segments):
        down = 1 + every * s
        for t in range(down, min(down + stance, steps)):
            contacts[t, s] = True
            traj[t, s, :2] = shape[s] + move * down + np.array([slide * (t - down), 0.0])
    return traj, contacts


def test_a_laid_straight_track_has_the_expected_geometry():
    traj, contacts = _laid_track()
    (track,) = contact_tracks(traj, contacts)
    assert track.segments == (0, 1, 2, 3, 4, 5)  # in the order they were laid
    assert track.touchdowns == (1, 3, 5, 7, 9, 11)
    assert (track.first_step, track.last_step) == (1, 14)
    # imprint s lies at s * (spacing along 20 degrees) + travel * (1 + 2 s): a straight line
    step = SPACING * np.array([math.cos(math.radians(20)), math.sin(math.radians(20))])
    step += 2 * np.array([0.0, 0.02])
    assert track.orientation_deg == pytest.approx(math.degrees(math.atan2(step[1], step[0])))
    assert track.rms_offset_m == pytest.approx(0.0, abs=1e-12)
    assert track.length_m == pytest.approx(5 * float(np.hypot(*step)))
    com = traj[:, :, :2].mean(axis=1)
    move = com[14] - com[1]  # the heading while the track was laid
    assert track.travel_deg == pytest.approx(math.degrees(math.atan2(move[1], move[0])))
    assert track.travel_deg == pytest.approx(90.0, abs=5.0)
    expected = track.travel_deg - track.orientation_deg
    assert track.angle_deg == pytest.approx(min(expected % 180, 180 - expected % 180))
    assert contact_track_angle(traj, contacts) == pytest.approx(track.angle_deg)
    assert mean_track_angle([track]) == pytest.approx(track.angle_deg)
    np.testing.assert_allclose(track.line(), track.footprints[[0, -1]], atol=1e-12)


def test_segment_spacing_is_the_median_neighbour_distance():
    traj, _ = _laid_track()
    assert segment_spacing(traj) == pytest.approx(SPACING)
    assert math.isnan(segment_spacing(traj[:, :1]))


def test_simultaneous_contacts_lay_no_track():
    traj, _ = _laid_track(travel=(0.0, 0.0))
    contacts = np.zeros(traj.shape[:2], dtype=bool)
    contacts[2:5, :] = True  # the whole body down at once
    assert contact_tracks(traj, contacts) == []
    assert math.isnan(contact_track_angle(traj, contacts))


def test_sliding_contacts_leave_no_imprint():
    # 2 cm per step on the ground: 0.2 spacings, a skid, not a stationary imprint
    traj, contacts = _laid_track(slide=0.02)
    assert contact_tracks(traj, contacts) == []
    traj, contacts = _laid_track(slide=0.005)  # 0.05 spacings: still planted
    assert len(contact_tracks(traj, contacts)) == 1


def test_a_curved_or_short_chain_is_not_a_track():
    traj, contacts = _laid_track(bend_deg=18.0, travel=(0.0, 0.0))  # a 90 degree arc
    assert contact_tracks(traj, contacts) == []
    (arc,) = contact_tracks(traj, contacts, max_rms=1.0)
    assert arc.rms_offset_m > 0.05 * arc.length_m
    traj, contacts = _laid_track(segments=4, travel=(0.0, 0.0))  # 3 spacings: too short
    assert contact_tracks(traj, contacts) == []
    assert len(contact_tracks(traj, contacts, min_length=2.0)) == 1


def test_track_without_travel_has_no_angle():
    traj, contacts = _laid_track(travel=(0.0, 0.0))
    (track,) = contact_tracks(traj, contacts)
    assert track.orientation_deg == pytest.approx(20.0)
    assert math.isnan(track.angle_deg)
    assert math.isnan(contact_track_angle(traj, contacts))


def test_input_checks():
    traj, contacts = _laid_track()
    with pytest.raises(ValueError, match="ground_contacts"):
        contact_tracks(traj, contacts[:, :-1])
    with pytest.raises(ValueError, match="trajectory"):
        contact_tracks(traj[:, :, 0], contacts)
    with pytest.raises(ValueError, match="min_footprints"):
        contact_tracks(traj, contacts, min_footprints=1)
    with pytest.raises(ValueError, match="max_slip"):
        contact_tracks(traj, contacts, max_slip=0.0)
    assert contact_tracks(traj[:1], contacts[:1]) == []  # one step: nothing laid after anything


def test_reference_sidewinding_lays_parallel_diagonal_tracks(reference_recording, physics):
    """The reference serpenoid on the default physics: 10 tracks at 55.0 degrees (measured;
    9 at 55.4 under the earlier rows model at 5 ms).

    7 of them laid by all 15 segments (tail first); each 55-58 degrees to the heading
    at the time, but the last, laid as the trial ends (49); consecutive tracks parallel
    (the body turns slowly, 4 degrees per period at most) and one gait period of
    travel apart.
    """
    rec = reference_recording
    assert rec.result.direction_class == "lateral"
    tracks = contact_tracks(rec.trajectory, rec.ground_contacts)
    assert 8 <= len(tracks) <= 11
    full = [t for t in tracks if len(set(t.segments)) == physics.segments]
    assert len(full) >= 6
    for t in tracks:
        assert 45.0 < t.angle_deg < 62.0  # diagonal: neither along the heading nor across it
        assert t.rms_offset_m < 0.02 * t.length_m  # a straight line
    for t in full:
        assert t.length_m > 0.9 * physics.body_length  # the body lies along its track
    orientations = np.array([t.orientation_deg for t in full])
    assert np.all(np.abs(np.diff(orientations)) < 5.0)
    # consecutive tracks are laid one gait period (2 pi / omega steps) apart in time and
    # so lie one period's travel of the centre of mass apart on the ground
    period = round(2 * math.pi / REFERENCE_SERPENOID[2])
    com = rec.trajectory[:, :, :2].mean(axis=1)
    per_period = float(np.linalg.norm(com[-1] - com[0])) * period / (len(com) - 1)
    centres = np.array([t.footprints.mean(axis=0) for t in full])
    gaps = np.linalg.norm(np.diff(centres, axis=0), axis=1)
    assert np.all((gaps > 0.8 * per_period) & (gaps < 1.2 * per_period))
    assert np.all(np.abs(np.diff([t.first_step for t in full]) - period) <= 2)
    angle = contact_track_angle(rec.trajectory, rec.ground_contacts)
    assert 53.0 < angle < 58.0  # the README's 55 degrees


def test_reference_on_the_smoke_physics(smoke_physics):
    """61 steps of the reference gait under dWorldStep: 4 tracks, the same angle (55.0
    measured). (QuickStep at the smoke's 10 ms lays 2, at 58 degrees.)"""
    p = dataclasses.replace(smoke_physics, solver="step")
    rec = record(*serpenoid_tables(*REFERENCE_SERPENOID, p), p)
    tracks = contact_tracks(rec.trajectory, rec.ground_contacts)
    assert 3 <= len(tracks) <= 5
    assert 52.0 < contact_track_angle(rec.trajectory, rec.ground_contacts) < 58.0


def test_zero_gait_lays_no_track(zero_recording):
    rec = zero_recording
    assert rec.ground_contacts[1:].all()  # lying flat the whole trial
    assert contact_tracks(rec.trajectory, rec.ground_contacts) == []
    assert math.isnan(contact_track_angle(rec.trajectory, rec.ground_contacts))


def test_a_flat_lateral_wave_and_a_constant_program_lay_no_track(smoke_physics):
    """No lift (pitch 0), or no change in time: the segments skid or lie, none is laid
    (dWorldStep: the recording the thresholds below were measured on)."""
    p = dataclasses.replace(smoke_physics, solver="step")
    flat = serpenoid_tables(0.5, 0.0, *REFERENCE_SERPENOID[2:], p)
    rec = record(*flat, p)
    assert rec.ground_contacts[1:].mean() > 0.9  # on the ground nearly all the time
    assert contact_tracks(rec.trajectory, rec.ground_contacts) == []
    shape = (p.control_steps, p.joints)
    rec = record(np.full(shape, -math.pi / 4), np.full(shape, math.pi / 4), p)
    assert rec.result.displacement_m > 0.05  # it does move a little: rocking, not laying
    assert contact_tracks(rec.trajectory, rec.ground_contacts) == []
