"""Ground-contact tracks: a synthetic case with a known answer, and the real gaits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from snakebot.analysis.tracks import contact_track_angle, contact_tracks


def _synthetic(segments: int = 5, steps: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A body along x drifting +y at 0.01 m/step; segment s touches down alone at step
    segments-1-s, so its footprints lie on the line through (0.1 s, 0.01 (segments-1-s))."""
    traj = np.zeros((steps, segments, 3))
    for t in range(steps):
        traj[t, :, 0] = 0.1 * np.arange(segments)
        traj[t, :, 1] = 0.01 * t
    contacts = np.zeros((steps, segments), dtype=bool)
    for s in range(segments):
        contacts[segments - 1 - s, s] = True
    return traj, contacts


def test_synthetic_track_has_the_expected_geometry():
    traj, contacts = _synthetic()
    (track,) = contact_tracks(traj, contacts)
    assert track.segments == (4, 3, 2, 1, 0)  # in the order they were laid
    assert (track.first_step, track.last_step) == (0, 4)
    # the line (1, -0.1) against the heading (0, 1)
    assert track.orientation_deg == pytest.approx(180.0 - math.degrees(math.atan(0.1)))
    assert track.travel_deg == pytest.approx(90.0)
    assert track.angle_deg == pytest.approx(90.0 - math.degrees(math.atan(0.1)))
    assert track.rms_offset_m == pytest.approx(0.0, abs=1e-12)
    assert track.length_m == pytest.approx(math.hypot(0.4, 0.04))
    assert contact_track_angle(traj, contacts) == pytest.approx(track.angle_deg)


def test_simultaneous_contacts_lay_no_track():
    traj, _ = _synthetic()
    contacts = np.zeros(traj.shape[:2], dtype=bool)
    contacts[2:5, :] = True  # the whole body down at once
    assert contact_tracks(traj, contacts) == []
    assert math.isnan(contact_track_angle(traj, contacts))


def test_track_without_travel_has_no_angle():
    traj, contacts = _synthetic()
    traj[:, :, 1] = 0.0
    (track,) = contact_tracks(traj, contacts)
    assert math.isnan(track.angle_deg)
    assert math.isnan(contact_track_angle(traj, contacts))


def test_input_checks():
    traj, contacts = _synthetic()
    with pytest.raises(ValueError, match="ground_contacts"):
        contact_tracks(traj, contacts[:, :-1])
    with pytest.raises(ValueError, match="trajectory"):
        contact_tracks(traj[:, :, 0], contacts)
    with pytest.raises(ValueError, match="min_footprints"):
        contact_tracks(traj, contacts, min_footprints=1)


def test_reference_sidewinding_lays_parallel_diagonal_tracks(reference_recording, physics):
    rec = reference_recording
    assert rec.result.gait == "sidewinding"
    tracks = contact_tracks(rec.trajectory, rec.ground_contacts)
    full = [t for t in tracks if len(t.segments) == physics.segments]
    assert len(full) >= 5  # one track per gait period, each laid by the whole body
    for t in full:
        assert t.length_m > 0.7 * physics.body_length
        assert t.rms_offset_m < 0.05 * t.length_m  # a straight line
    orientations = np.array([t.orientation_deg for t in full])
    assert np.all(np.abs(np.diff(orientations)) < 10.0)  # consecutive tracks are parallel
    centres = np.array([t.footprints.mean(axis=0) for t in full])
    assert np.all(np.linalg.norm(np.diff(centres, axis=0), axis=1) > 4 * physics.radius)
    angle = contact_track_angle(rec.trajectory, rec.ground_contacts)
    assert 30.0 < angle < 75.0  # diagonal: neither along the heading nor across it
    angles = [t.angle_deg for t in full]
    assert max(angles) - min(angles) < 10.0


def test_zero_gait_lays_no_track(zero_recording):
    rec = zero_recording
    assert rec.ground_contacts[1:].all()  # lying flat the whole trial
    assert contact_tracks(rec.trajectory, rec.ground_contacts) == []
    assert math.isnan(contact_track_angle(rec.trajectory, rec.ground_contacts))
