"""Ground-contact tracks of a gait (paper Fig. 3b: sidewinding leaves diagonal lines).

A sidewinding body is laid down on the ground one segment after the other, and
each segment stays put while it touches the ground. What it leaves is a series of
parallel straight lines, the tracks, at an angle to the direction of travel.

How a track is found (:func:`contact_tracks`):

1. A *footprint* is one stance episode of one segment: a maximal run of
   consecutive control steps in which that segment touches the ground. Its
   position is the mean (x, y) of the segment centre over the episode (the
   contact point lies under the centre of a sphere).
2. A footprint of segment ``s`` (steps ``a0..a1``) is followed by a footprint of
   a neighbouring segment ``s +/- 1`` (steps ``b0..b1``) when the neighbour touches
   down *later*, while ``s`` is still down or right after it lifts:
   ``a0 < b0 <= a1 + 1``. Touching down at the same step is not following, so a
   body that merely lies flat (every segment down from the first step) lays no track.
3. A track is a connected group of footprints (linked as in 2, in either
   direction) with at least ``min_footprints`` members. Its orientation is the
   principal axis (PCA) of its footprint positions.
4. The travel direction for a track is the displacement of the centre of mass
   (mean of the segment centres: the segments have equal mass) from the first to
   the last step of the track, so a gait that curves slowly is compared with
   its local heading, not the heading of the whole trial.

:func:`contact_track_angle` is the footprint-weighted mean, over tracks, of the
angle between a track line and its travel direction: 0 degrees for a track along
the direction of travel, 90 for one across it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: A track whose local centre-of-mass displacement is smaller than this has no heading.
MIN_TRAVEL_M = 0.01


@dataclass(frozen=True)
class ContactTrack:
    """One track: its footprints and its fitted line."""

    footprints: np.ndarray  # (k, 2): footprint positions (x, y), metres, in linking order
    segments: tuple[int, ...]  # the segment of each footprint
    first_step: int  # first control step of any of its footprints
    last_step: int  # last control step of any of its footprints
    orientation_deg: float  # direction of the fitted line, in [0, 180) from +x
    length_m: float  # extent of the footprints along the line
    rms_offset_m: float  # RMS distance of the footprints from the line (straightness)
    travel_deg: float  # heading of the centre of mass over first_step..last_step, from +x
    travel_m: float  # length of that displacement
    angle_deg: float  # angle between line and heading, in [0, 90]; NaN if travel_m is tiny


def _check(trajectory: np.ndarray, ground_contacts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    traj = np.asarray(trajectory, dtype=np.float64)
    contacts = np.asarray(ground_contacts, dtype=bool)
    if traj.ndim != 3 or traj.shape[2] < 2:
        raise ValueError(f"trajectory must have shape (steps, segments, 2 or 3), got {traj.shape}")
    if contacts.shape != traj.shape[:2]:
        raise ValueError(
            f"ground_contacts must have shape {traj.shape[:2]} (steps, segments), "
            f"got {contacts.shape}"
        )
    return traj, contacts


def _footprints(traj: np.ndarray, contacts: np.ndarray) -> list[tuple[int, int, int, np.ndarray]]:
    """Every stance episode as (segment, first step, last step, mean xy)."""
    out = []
    steps, segments = contacts.shape
    for s in range(segments):
        column = np.concatenate([[False], contacts[:, s], [False]]).astype(np.int8)
        edges = np.diff(column)
        starts = np.flatnonzero(edges == 1)
        ends = np.flatnonzero(edges == -1) - 1
        for a, b in zip(starts, ends, strict=True):
            out.append((s, int(a), int(b), traj[a : b + 1, s, :2].mean(axis=0)))
    return out


def _axial_deg(dx: float, dy: float) -> float:
    """Direction of an undirected line, in [0, 180)."""
    return math.degrees(math.atan2(dy, dx)) % 180.0


def _line_angle(a_deg: float, b_deg: float) -> float:
    """Angle between two lines (directions taken modulo 180), in [0, 90]."""
    d = abs(a_deg - b_deg) % 180.0
    return min(d, 180.0 - d)


def contact_tracks(
    trajectory: np.ndarray,
    ground_contacts: np.ndarray,
    min_footprints: int = 3,
) -> list[ContactTrack]:
    """The ground-contact tracks of one trial, in order of their first step.

    ``trajectory`` is ``(steps, segments, 3)`` (or 2) metres, ``ground_contacts``
    ``(steps, segments)`` bool, as in :class:`snakebot.physics.Recording`. See the
    module docstring for the method.
    """
    if min_footprints < 2:
        raise ValueError(f"min_footprints must be >= 2 (a line needs two points): {min_footprints}")
    traj, contacts = _check(trajectory, ground_contacts)
    prints = _footprints(traj, contacts)
    parent = list(range(len(prints)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    by_segment: dict[int, list[int]] = {}
    for i, (s, _a0, _a1, _xy) in enumerate(prints):
        by_segment.setdefault(s, []).append(i)
    for i, (s, a0, a1, _xy) in enumerate(prints):
        for neighbour in (s - 1, s + 1):
            for j in by_segment.get(neighbour, []):
                if a0 < prints[j][1] <= a1 + 1:
                    parent[find(j)] = find(i)

    groups: dict[int, list[int]] = {}
    for i in range(len(prints)):
        groups.setdefault(find(i), []).append(i)

    com = traj[:, :, :2].mean(axis=1)
    tracks = []
    for members in groups.values():
        if len(members) < min_footprints:
            continue
        members.sort(key=lambda i: (prints[i][1], prints[i][0]))
        xy = np.array([prints[i][3] for i in members])
        centred = xy - xy.mean(axis=0)
        _u, _sv, vt = np.linalg.svd(centred, full_matrices=False)
        axis = vt[0]
        along = centred @ axis
        offset = centred @ np.array([-axis[1], axis[0]])
        first = min(prints[i][1] for i in members)
        last = max(prints[i][2] for i in members)
        move = com[last] - com[first]
        travel_m = float(np.hypot(*move))
        orientation = _axial_deg(float(axis[0]), float(axis[1]))
        travel_deg = math.degrees(math.atan2(float(move[1]), float(move[0])))
        angle = _line_angle(orientation, travel_deg) if travel_m >= MIN_TRAVEL_M else math.nan
        tracks.append(
            ContactTrack(
                footprints=xy,
                segments=tuple(prints[i][0] for i in members),
                first_step=first,
                last_step=last,
                orientation_deg=orientation,
                length_m=float(np.ptp(along)),
                rms_offset_m=float(np.sqrt(np.mean(offset**2))),
                travel_deg=travel_deg,
                travel_m=travel_m,
                angle_deg=angle,
            )
        )
    tracks.sort(key=lambda t: (t.first_step, t.segments))
    return tracks


def contact_track_angle(
    trajectory: np.ndarray,
    ground_contacts: np.ndarray,
    min_footprints: int = 3,
) -> float:
    """Angle (degrees, 0..90) between the ground-contact tracks and the direction of travel.

    The footprint-weighted mean of :attr:`ContactTrack.angle_deg` over the tracks of
    :func:`contact_tracks` that have a heading. 0 means the body moves along its
    tracks (as in lateral undulation, where the body follows its own path), 90 means
    straight across them. NaN when there is no track (e.g. a body lying still) or no
    track with a heading.
    """
    tracks = [
        t
        for t in contact_tracks(trajectory, ground_contacts, min_footprints)
        if not math.isnan(t.angle_deg)
    ]
    if not tracks:
        return math.nan
    weights = np.array([len(t.segments) for t in tracks], dtype=np.float64)
    angles = np.array([t.angle_deg for t in tracks])
    return float(np.average(angles, weights=weights))
