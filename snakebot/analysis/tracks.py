"""Ground-contact tracks of a gait (paper Fig. 3b: sidewinding leaves diagonal lines).

A sidewinding body rolls onto the ground one segment after the other, and each
segment stays put while it touches the ground: the body is laid down along a
line, then lifted off it, while the rest of the body moves on. What it leaves are
short stationary imprints that line up, segment after segment, into straight
parallel tracks at an angle to the direction of travel. A body that slides over
the ground (lateral undulation without lift, an arc skidding sideways) leaves
smears instead, and a body that lies still leaves nothing laid one after the
other; neither has tracks.

Lengths below are in *segment spacings* unless said otherwise: the median
distance between the centres of neighbouring segments over the trial (2 radii
plus the joint gap, about 0.1 m for the paper's body), so the method does not
depend on the body's size.

How a track is found (:func:`contact_tracks`):

1. A *stance* is a maximal run of consecutive control steps in which one
   segment touches the ground: it starts at the segment's touch-down step and
   ends at its last step on the ground.
2. The segment is *planted* between two consecutive steps of a stance when its
   centre moves less than ``max_slip`` (0.1) spacings horizontally between them
   (1 cm per control step for the paper's body). A stance with no planted
   interval is a skid and leaves no imprint. Otherwise its *imprint* is the mean
   (x, y) of the segment centre over the longest run of planted steps (the
   contact point lies under the centre of a sphere).
3. An imprint ``a`` of segment ``s`` is *followed* by an imprint ``b`` of a
   neighbouring segment ``s +/- 1`` when ``b`` touches down strictly later than
   ``a``, no later than one step after ``a`` lifts off, and at most
   ``max_link`` (1.5) spacings from ``a``. Touching down at the same step is not
   following, so a body that lies down all at once (or never lifts) lays no
   track. Each imprint keeps at most one follower and one predecessor: the
   candidate pairs are taken in order of touch-down delay, then of distance, and
   a pair is skipped when it would reverse the direction (towards the head or the
   tail) of the chain it joins. The result is a set of chains, each a run of
   consecutive segments laid down one after the other.
4. A chain is a *track* when it has at least ``min_footprints`` imprints, the
   straight line fitted to its imprints (the principal axis, PCA: the total least
   squares line) is at least ``min_length`` (3.5) spacings long (about five
   segments in a row), and the RMS distance of the imprints from that line is at
   most ``max_rms`` (0.02) times its length: straight, since a circular arc
   bent by more than about 27 degrees already exceeds that.

How the angle is measured: the *travel direction* of a track is the displacement
of the centre of mass (mean of the segment centres: the segments have equal mass)
from the touch-down of its first imprint to the last contact step of its last
imprint, the time during which it was laid, so a gait that turns slowly is
compared with its heading at the time, not with the heading of the whole trial.
The track's angle is the angle between its fitted line and that direction, in
[0, 90] degrees: 0 for a track along the direction of travel, 90 for one across
it. It is NaN when the centre of mass moved less than :data:`MIN_TRAVEL_M`
meanwhile. :func:`contact_track_angle` is the footprint-weighted mean of the
track angles.

Why these conditions: linking by time alone (any neighbour that touches down
later) chains imprints of different tracks into zig-zags and counts skids as
tracks, which gives angles that mean nothing. Stationarity, the distance limit
and the one-follower rule keep a chain on one line on the ground; the length and
straightness tests drop the short arcs a rocking or hopping body leaves.

For the reference sidewinding serpenoid on the default physics
(:data:`snakebot.physics.REFERENCE_SERPENOID`, 180 steps) this gives 9 parallel
tracks, 7 of them laid by all 15 segments (tail first), one gait period (20 steps)
apart, each at 55-57 degrees to its travel (mean 55.4); the flat lateral wave, a
body lying still and time-constant programs give none.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

#: A track whose local centre-of-mass displacement is smaller than this has no heading.
MIN_TRAVEL_M = 0.01

#: Defaults of :func:`contact_tracks`, in segment spacings (see the module docstring) ...
MAX_SLIP = 0.1
MAX_LINK = 1.5
MIN_LENGTH = 3.5
#: ... except this one, a fraction of the track's own length.
MAX_RMS = 0.02


@dataclass(frozen=True)
class ContactTrack:
    """One track: its imprints (footprints) and its fitted line."""

    footprints: np.ndarray  # (k, 2): imprint positions (x, y), metres, in the order laid
    segments: tuple[int, ...]  # the segment of each footprint
    first_step: int  # touch-down step of the first footprint
    last_step: int  # last contact step of any of its footprints
    orientation_deg: float  # direction of the fitted line, in [0, 180) from +x
    length_m: float  # extent of the footprints along the line
    rms_offset_m: float  # RMS distance of the footprints from the line (straightness)
    travel_deg: float  # heading of the centre of mass over first_step..last_step, from +x
    travel_m: float  # length of that displacement
    angle_deg: float  # angle between line and heading, in [0, 90]; NaN if travel_m is tiny
    touchdowns: tuple[int, ...] = ()  # touch-down step of each footprint (increasing)

    def line(self) -> np.ndarray:
        """The fitted line as its two end points ``[[x0, y0], [x1, y1]]`` (metres).

        The ends are the extreme footprints projected onto the line, first-laid end
        first, so the segment drawn has the track's :attr:`length_m`.
        """
        theta = math.radians(self.orientation_deg)
        axis = np.array([math.cos(theta), math.sin(theta)])
        centre = self.footprints.mean(axis=0)
        along = (self.footprints - centre) @ axis
        ends = np.array([along.min(), along.max()])
        if along[0] > along[-1]:
            ends = ends[::-1]
        return centre + ends[:, None] * axis


@dataclass(frozen=True)
class _Imprint:
    segment: int
    touchdown: int  # first step of the stance
    liftoff: int  # last step of the stance
    xy: np.ndarray  # mean position over the longest planted run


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


def segment_spacing(trajectory: np.ndarray) -> float:
    """Median distance (metres) between the centres of neighbouring segments; NaN if none."""
    traj = np.asarray(trajectory, dtype=np.float64)
    if traj.ndim != 3 or traj.shape[0] == 0 or traj.shape[1] < 2:
        return math.nan
    return float(np.median(np.linalg.norm(np.diff(traj, axis=1), axis=2)))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """The maximal runs of True in a 1-d mask, as (first, last) indices."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def _imprints(traj: np.ndarray, contacts: np.ndarray, max_slip_m: float) -> list[_Imprint]:
    """Every stance with a planted interval, as an imprint (steps 1 and 2 of the method)."""
    xy = traj[:, :, :2]
    moved = np.linalg.norm(np.diff(xy, axis=0), axis=2)  # (steps - 1, segments)
    # planted[t, s]: segment s on the ground at t and t + 1, and nearly still in between
    planted = contacts[:-1] & contacts[1:] & (moved < max_slip_m)
    out = []
    for s in range(contacts.shape[1]):
        for a, b in _runs(contacts[:, s]):
            runs = _runs(planted[a:b, s])
            if not runs:
                continue
            p0, p1 = max(runs, key=lambda r: r[1] - r[0])  # first longest run
            still = xy[a + p0 : a + p1 + 2, s]  # interval p spans steps p and p + 1
            out.append(_Imprint(s, a, b, still.mean(axis=0)))
    return out


def _chains(prints: list[_Imprint], max_link_m: float) -> list[list[int]]:
    """Imprints linked into chains of followers (step 3 of the method), in laying order."""
    by_segment: dict[int, list[int]] = {}
    for i, p in enumerate(prints):
        by_segment.setdefault(p.segment, []).append(i)
    for members in by_segment.values():
        members.sort(key=lambda i: prints[i].touchdown)
    starts = {s: [prints[i].touchdown for i in m] for s, m in by_segment.items()}

    candidates = []
    for i, a in enumerate(prints):
        for neighbour in (a.segment - 1, a.segment + 1):
            members = by_segment.get(neighbour, [])
            # followers touch down in (a.touchdown, a.liftoff + 1]
            lo = bisect.bisect_right(starts.get(neighbour, []), a.touchdown)
            hi = bisect.bisect_right(starts.get(neighbour, []), a.liftoff + 1)
            for j in members[lo:hi]:
                distance = float(np.hypot(*(prints[j].xy - a.xy)))
                if distance <= max_link_m:
                    candidates.append((prints[j].touchdown - a.touchdown, distance, i, j))
    candidates.sort()

    after = [-1] * len(prints)
    before = [-1] * len(prints)
    for _delay, _distance, i, j in candidates:
        if after[i] >= 0 or before[j] >= 0:
            continue
        step = prints[j].segment - prints[i].segment
        if before[i] >= 0 and prints[i].segment - prints[before[i]].segment != step:
            continue
        if after[j] >= 0 and prints[after[j]].segment - prints[j].segment != step:
            continue
        after[i], before[j] = j, i

    chains = []
    for i in range(len(prints)):
        if before[i] < 0:
            chain = [i]
            while after[chain[-1]] >= 0:
                chain.append(after[chain[-1]])
            chains.append(chain)
    return chains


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
    *,
    max_slip: float = MAX_SLIP,
    max_link: float = MAX_LINK,
    min_length: float = MIN_LENGTH,
    max_rms: float = MAX_RMS,
) -> list[ContactTrack]:
    """The ground-contact tracks of one trial, in order of their first touch-down.

    ``trajectory`` is ``(steps, segments, 3)`` (or 2) metres, ``ground_contacts``
    ``(steps, segments)`` bool, as in :class:`snakebot.physics.Recording`.
    ``max_slip``, ``max_link`` and ``min_length`` are in segment spacings
    (:func:`segment_spacing`), ``max_rms`` is a fraction of a track's length; the
    module docstring gives the method.
    """
    if min_footprints < 2:
        raise ValueError(f"min_footprints must be >= 2 (a line needs two points): {min_footprints}")
    for name, value in (("max_slip", max_slip), ("max_link", max_link), ("max_rms", max_rms)):
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value}")
    traj, contacts = _check(trajectory, ground_contacts)
    spacing = segment_spacing(traj)
    if traj.shape[0] < 2 or not spacing > 0:
        return []  # one step or one segment: nothing is laid after anything
    prints = _imprints(traj, contacts, max_slip * spacing)
    com = traj[:, :, :2].mean(axis=1)
    tracks = []
    for chain in _chains(prints, max_link * spacing):
        if len(chain) < min_footprints:
            continue
        xy = np.array([prints[i].xy for i in chain])
        centred = xy - xy.mean(axis=0)
        _u, _sv, vt = np.linalg.svd(centred, full_matrices=False)
        axis = vt[0]
        along = centred @ axis
        rms = float(np.sqrt(np.mean((centred @ np.array([-axis[1], axis[0]])) ** 2)))
        length = float(np.ptp(along))
        if length < min_length * spacing or rms > max_rms * length:
            continue
        first = prints[chain[0]].touchdown
        last = max(prints[i].liftoff for i in chain)
        move = com[last] - com[first]
        travel_m = float(np.hypot(*move))
        orientation = _axial_deg(float(axis[0]), float(axis[1]))
        travel_deg = math.degrees(math.atan2(float(move[1]), float(move[0])))
        angle = _line_angle(orientation, travel_deg) if travel_m >= MIN_TRAVEL_M else math.nan
        tracks.append(
            ContactTrack(
                footprints=xy,
                segments=tuple(prints[i].segment for i in chain),
                first_step=first,
                last_step=last,
                orientation_deg=orientation,
                length_m=length,
                rms_offset_m=rms,
                travel_deg=travel_deg,
                travel_m=travel_m,
                angle_deg=angle,
                touchdowns=tuple(prints[i].touchdown for i in chain),
            )
        )
    tracks.sort(key=lambda t: (t.first_step, t.segments))
    return tracks


def mean_track_angle(tracks: list[ContactTrack]) -> float:
    """Footprint-weighted mean of the tracks' :attr:`ContactTrack.angle_deg`; NaN if none."""
    rated = [t for t in tracks if not math.isnan(t.angle_deg)]
    if not rated:
        return math.nan
    weights = np.array([len(t.segments) for t in rated], dtype=np.float64)
    return float(np.average([t.angle_deg for t in rated], weights=weights))


def contact_track_angle(
    trajectory: np.ndarray,
    ground_contacts: np.ndarray,
    min_footprints: int = 3,
    *,
    max_slip: float = MAX_SLIP,
    max_link: float = MAX_LINK,
    min_length: float = MIN_LENGTH,
    max_rms: float = MAX_RMS,
) -> float:
    """Angle (degrees, 0..90) between the ground-contact tracks and the direction of travel.

    The footprint-weighted mean of :attr:`ContactTrack.angle_deg` over the tracks of
    :func:`contact_tracks` (same arguments) that have a
    heading. 0 means the body moves along its tracks, 90 straight across them; the
    reference sidewinding gait gives about 56. NaN when there is no track (a body
    that lies still, slides or never lifts a segment) or no track with a heading.
    """
    tracks = contact_tracks(
        trajectory,
        ground_contacts,
        min_footprints,
        max_slip=max_slip,
        max_link=max_link,
        min_length=min_length,
        max_rms=max_rms,
    )
    return mean_track_angle(tracks)
