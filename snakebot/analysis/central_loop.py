"""The path of the central segment around the centre of mass (paper Fig. 3a).

In sidewinding the body moves like a rolling helix: seen from the centre of
mass, each segment goes round a loop once per gait period, like a point on a
wheel. :func:`central_loop` measures that loop for the central segment:

- ``relative``: the segment centre minus the centre of mass (the mean of the
  segment centres: the segments have equal mass), per control step;
- the loop's plane is the best-fit plane (PCA) of that path; ``major_m`` and
  ``minor_m`` are the semi-axes of the ellipse with the same spread along the two
  principal directions (sqrt(2) times the standard deviation: a circle of radius
  r gives r and r), ``radius_m`` their quadratic mean (r for a circle);
- ``turns``: how many times the path goes round the loop centre (the unwrapped
  angle in the loop plane over 2 pi); ``period_s`` the trial time per turn;
- ``closure``: after each full turn, how far the path is from where the turn
  began, on average, in loop radii: 0 for a closed loop traced again and again.

A path smaller than :data:`MIN_LOOP_RADIUS_M` is a point (a body lying still):
no turns, no period, no closure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Below this radius the central segment does not loop: it stays put relative to the body.
MIN_LOOP_RADIUS_M = 1e-3


@dataclass(frozen=True)
class CentralLoop:
    """The central segment's path around the centre of mass, and its loop."""

    segment: int
    relative: np.ndarray  # (steps, 3): segment centre minus centre of mass, metres
    radius_m: float
    major_m: float
    minor_m: float
    normal: tuple[float, float, float]  # unit normal of the loop plane
    turns: float
    period_s: float  # NaN without a full turn
    closure: float  # NaN without a full turn

    def metrics(self) -> dict[str, float | int]:
        """The loop as the gait analysis reports it, one ``loop_*`` number each."""
        return {
            "loop_segment": self.segment,
            "loop_radius_m": self.radius_m,
            "loop_major_m": self.major_m,
            "loop_minor_m": self.minor_m,
            "loop_turns": self.turns,
            "loop_period_s": self.period_s,
            "loop_closure": self.closure,
        }


def central_segment(segments: int) -> int:
    """The middle segment: 7 of 0..14."""
    return segments // 2


def central_loop(trajectory: np.ndarray, dt: float, segment: int | None = None) -> CentralLoop:
    """Measure the loop of ``segment`` (default the central one) around the centre of mass.

    ``trajectory`` is ``(steps, segments, 3)`` metres, one row per control step of
    ``dt`` seconds, as in :class:`snakebot.physics.Recording`.
    """
    traj = np.asarray(trajectory, dtype=np.float64)
    if traj.ndim != 3 or traj.shape[2] != 3 or traj.shape[0] < 1:
        raise ValueError(f"trajectory must have shape (steps, segments, 3), got {traj.shape}")
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    segments = traj.shape[1]
    chosen = central_segment(segments) if segment is None else int(segment)
    if not 0 <= chosen < segments:
        raise ValueError(f"segment {chosen} out of range 0..{segments - 1}")
    relative = traj[:, chosen, :] - traj.mean(axis=1)
    centred = relative - relative.mean(axis=0)
    _u, singular, vt = np.linalg.svd(centred, full_matrices=False)
    spread = singular / math.sqrt(max(len(centred), 1))  # standard deviation per axis
    spread = np.concatenate([spread, np.zeros(3 - spread.size)])
    major, minor = math.sqrt(2.0) * float(spread[0]), math.sqrt(2.0) * float(spread[1])
    radius = math.sqrt((major**2 + minor**2) / 2.0)
    normal = vt[2] if vt.shape[0] == 3 else np.array([0.0, 0.0, 1.0])
    nan = math.nan
    if radius < MIN_LOOP_RADIUS_M or vt.shape[0] < 2:
        return CentralLoop(
            chosen, relative, radius, major, minor, _unit_tuple(normal), 0.0, nan, nan
        )

    in_plane = np.stack([centred @ vt[0], centred @ vt[1]], axis=1)
    angle = np.unwrap(np.arctan2(in_plane[:, 1], in_plane[:, 0]))
    swept = np.abs(angle - angle[0])
    turns = float(swept.max()) / (2.0 * math.pi)
    # the first step at which each full turn is complete
    ends = [int(np.argmax(swept >= 2.0 * math.pi * k)) for k in range(1, int(turns) + 1)]
    if ends:
        starts = [0, *ends[:-1]]
        gaps = np.linalg.norm(relative[ends] - relative[starts], axis=1)
        closure = float(gaps.mean()) / radius
        period = (ends[-1] * dt) / len(ends)
    else:
        closure = period = nan
    return CentralLoop(
        chosen, relative, radius, major, minor, _unit_tuple(normal), turns, period, closure
    )


def _unit_tuple(vector: np.ndarray) -> tuple[float, float, float]:
    v = np.asarray(vector, dtype=np.float64)
    norm = float(np.linalg.norm(v))
    v = v / norm if norm > 0 else np.array([0.0, 0.0, 1.0])
    return (float(v[0]), float(v[1]), float(v[2]))
