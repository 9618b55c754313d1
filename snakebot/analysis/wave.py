"""Whether a gait is a travelling wave, read off its angle tables.

Sidewinding (and every serpenoid gait) is a wave that travels along the body: each
joint repeats its neighbour's motion a little later. An in-phase arc, the gait most
of today's champions found (every joint at the same ``sin time``), is no wave at
all, and a standing wave flips its neighbours' phase by 0 or pi. So a gait is a
*travelling wave* (:func:`travelling_wave`) when:

1. its tables vary along the body (the programs use ``segment_id``, and it does not
   cancel out): some control step has joints at different desired angles;
2. at the dominant temporal frequency of its stronger table (pitch or yaw: the one
   with more power at its own dominant frequency; the time mean of every joint taken
   out first), the phase advances steadily from joint to joint: the amplitude-weighted
   mean of the neighbour-to-neighbour phase steps, as unit vectors, has a length
   (*coherence*) of at least :data:`MIN_COHERENCE`; and
3. that mean step, over the whole body (joints - 1 steps), adds up to at least a
   quarter of a wavelength (:data:`MIN_BODY_PHASE_RAD`), and the step itself stays
   that far from pi (a step near pi alternates neighbours: a standing pattern).

For the reference serpenoid (0.7 rad a joint) the step is 0.7 rad with coherence 1;
``(sin time)`` on every joint has no variation along the body; the thresholds were
fixed before the gait study used them (docs/physics.md, "The gait study").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

#: Least length of the mean phase step's unit vector: the steps agree.
MIN_COHERENCE = 0.7
#: Least phase advance over the whole body: a quarter of a wavelength.
MIN_BODY_PHASE_RAD = math.pi / 2


@dataclass(frozen=True)
class Wave:
    """The travelling-wave measures of one gait (NaN where a value does not exist)."""

    travelling: bool
    varies_along_body: bool
    table: str  # "pitch" or "yaw": the table measured (the stronger one), "" if none varies
    period_steps: float  # of the dominant temporal frequency, in control steps
    phase_step_rad: float  # mean phase advance from joint j to j + 1, in (-pi, pi]
    coherence: float  # in [0, 1]

    def as_dict(self) -> dict[str, Any]:
        """The wave's fields, NaN as None (JSON has no NaN)."""
        return {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in asdict(self).items()
        }


def _dominant(table: np.ndarray) -> tuple[float, int, np.ndarray]:
    """(power at the dominant non-zero frequency, its bin, each joint's coefficient)."""
    if np.ptp(table, axis=0).max() == 0:  # constant in time (exactly: no rounding residue)
        return 0.0, 0, np.zeros(table.shape[1], dtype=complex)
    centred = table - table.mean(axis=0, keepdims=True)
    spectrum = np.fft.rfft(centred, axis=0)
    power = (np.abs(spectrum) ** 2).sum(axis=1)
    power[0] = 0.0
    k = int(np.argmax(power))
    return float(power[k]), k, spectrum[k]


def travelling_wave(pitch: np.ndarray, yaw: np.ndarray) -> Wave:
    """The travelling-wave measures of the (steps, joints) tables ``pitch`` and ``yaw``."""
    pitch = np.asarray(pitch, dtype=np.float64)
    yaw = np.asarray(yaw, dtype=np.float64)
    steps, joints = pitch.shape
    varies = bool(np.ptp(pitch, axis=1).max() > 0 or np.ptp(yaw, axis=1).max() > 0)
    candidates = [(*_dominant(t), name) for t, name in ((pitch, "pitch"), (yaw, "yaw"))]
    power, k, coefficients, name = max(candidates, key=lambda c: c[0])
    if power <= 0 or joints < 2 or steps < 2:
        return Wave(False, varies, "", math.nan, math.nan, 0.0)
    weights = np.abs(coefficients[:-1]) * np.abs(coefficients[1:])
    steps_between = np.angle(coefficients[1:] * np.conj(coefficients[:-1]))
    total = weights.sum()
    if total <= 0:
        return Wave(False, varies, name, steps / k, math.nan, 0.0)
    mean = (weights * np.exp(1j * steps_between)).sum() / total
    coherence = float(abs(mean))
    step = float(np.angle(mean))
    least = MIN_BODY_PHASE_RAD / (joints - 1)
    travelling = varies and coherence >= MIN_COHERENCE and least <= abs(step) <= math.pi - least
    return Wave(travelling, varies, name, steps / k, step, coherence)
