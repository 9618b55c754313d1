"""Python face of the simulator core: settings in, trial results out.

The core (``snakebot._core``) simulates one trial per call in a fresh ODE
world, after ``dRandSetSeed(physics.ode_seed)``: the fitness of a pair of
angle tables depends on nothing but the tables, the damage and these settings.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from snakebot import _core
from snakebot.config import PhysicsConfig
from snakebot.errors import DamageError

#: Motion within this many degrees of perpendicular to the mean body axis is lateral.
LATERAL_TOLERANCE_DEG = 30.0
#: Below this displacement (1% of the default body length) the direction means nothing: a
#: trial has no direction class, heading or travel axis (Fig. 3a and animations too).
STATIONARY_DISPLACEMENT_M = 0.015


@dataclass(frozen=True)
class TrialResult:
    """Outcome of one trial; picklable, so it crosses process boundaries."""

    fitness: float
    displacement_m: float
    dx: float
    dy: float
    direction_deg: float
    valid: bool
    reason: str
    physics_steps: int
    #: CPU time of the simulating thread: a cost, not part of the result.
    cpu_seconds: float = field(default=0.0, compare=False)

    @property
    def direction_class(self) -> str:
        """Where the trial went against the body's axis (:func:`direction_class`)."""
        return direction_class(self.direction_deg, self.displacement_m)

    def as_dict(self) -> dict[str, object]:
        """The result's fields and its direction class, for JSON."""
        out: dict[str, object] = asdict(self)
        out["direction_class"] = self.direction_class
        return out


@dataclass(frozen=True)
class Recording:
    """Everything a figure needs about one trial."""

    result: TrialResult
    trajectory: np.ndarray  # (control_steps + 1, segments, 3), metres
    ground_contacts: np.ndarray  # (control_steps + 1, segments), bool
    joint_angles: np.ndarray  # (control_steps + 1, joints, 2): actual (pitch, yaw), rad


def direction_class(direction_deg: float, displacement_m: float) -> str:
    """Where a trial went against its mean body axis: 'lateral' within 30 degrees of
    perpendicular, 'axial' within 30 degrees of the axis, else 'oblique'; 'stationary'
    below 1.5 cm. Only the direction: whether a lateral gait is sidewinding is
    :func:`snakebot.analysis.gait.classify_gait`'s question."""
    if displacement_m < STATIONARY_DISPLACEMENT_M:
        return "stationary"
    if direction_deg >= 90.0 - LATERAL_TOLERANCE_DEG:
        return "lateral"
    if direction_deg <= LATERAL_TOLERANCE_DEG:
        return "axial"
    return "oblique"


_ROLLING_MODELS = {
    "rows": _core.RollingModel.ROWS,
    "torque": _core.RollingModel.TORQUE,
    "none": _core.RollingModel.NONE,
}

_FRICTION_DIRECTIONS = {
    "axes": _core.FrictionDirections.AXES,
    "slip": _core.FrictionDirections.SLIP,
}

_DAMAGE_MODES = {
    "limp": _core.DamageMode.LIMP,
    "held": _core.DamageMode.HELD,
    "locked": _core.DamageMode.LOCKED,
}

#: PhysicsConfig fields that shape the angle tables (snakebot.gp.phenotype) and never
#: reach the core, which runs the tables it is given.
TABLE_FIELDS = ("time_unit", "angle_saturation")


@functools.lru_cache(maxsize=32)
def sim_params(physics: PhysicsConfig) -> _core.SimParams:
    """The core's settings object for a (validated) PhysicsConfig."""
    params = _core.SimParams()
    for name, value in asdict(physics).items():
        if name == "solver":
            params.solver = _core.Solver.STEP if value == "step" else _core.Solver.QUICKSTEP
        elif name == "rolling_model":
            params.rolling_model = _ROLLING_MODELS[value]
        elif name == "friction_directions":
            params.friction_directions = _FRICTION_DIRECTIONS[value]
        elif name == "damage_mode":
            params.damage_mode = _DAMAGE_MODES[value]
        elif name in TABLE_FIELDS:
            continue
        elif name == "ode_seed":
            params.seed = value
        else:
            setattr(params, name, value)
    params.check()
    return params


def check_damaged(
    damaged: Sequence[int], physics: PhysicsConfig, option: str | None = None
) -> tuple[int, ...]:
    """Sorted unique damaged segment indices; segment j's joint links segments j and j+1.

    The check of indices where they come in (an option, named by ``option`` in the
    error; the library's front doors); below that, the core guards its own input."""
    out = sorted(set(int(s) for s in damaged))
    last = physics.joints - 1
    where = f"{option}: " if option else ""
    for segment in out:
        if not 0 <= segment <= last:
            raise DamageError(
                f"{where}damaged segment {segment} is out of range: segments 0..{last} have a "
                f"joint (segment {physics.segments - 1}, the tail, has none)"
            )
    return tuple(out)


def _result(core: _core.TrialResult) -> TrialResult:
    return TrialResult(
        fitness=core.fitness,
        displacement_m=core.displacement,
        dx=core.dx,
        dy=core.dy,
        direction_deg=core.direction_deg,
        valid=core.valid,
        reason=core.reason,
        physics_steps=core.physics_steps,
        cpu_seconds=core.cpu_seconds,
    )


def simulate(
    pitch: np.ndarray,
    yaw: np.ndarray,
    physics: PhysicsConfig,
    damaged: Sequence[int] = (),
) -> TrialResult:
    """Simulate one trial. pitch drives the horizontal actuators, yaw the vertical ones;
    ``damaged`` holds the indices of limp segments (checked where they came in, and by
    the core)."""
    core = _core.simulate(pitch, yaw, sim_params(physics), list(damaged))
    return _result(core)


def record(
    pitch: np.ndarray,
    yaw: np.ndarray,
    physics: PhysicsConfig,
    damaged: Sequence[int] = (),
) -> Recording:
    """Simulate one trial and keep every segment's position and ground contact per step."""
    core = _core.simulate(pitch, yaw, sim_params(physics), list(damaged), record=True)
    return Recording(
        result=_result(core),
        trajectory=core.trajectory(physics.segments),
        ground_contacts=core.ground_contacts(physics.segments),
        joint_angles=core.joint_angles(physics.segments),
    )


def simulate_batch(
    pitches: np.ndarray,
    yaws: np.ndarray,
    physics: PhysicsConfig,
    damaged: Sequence[int] = (),
) -> list[TrialResult]:
    """Simulate many trials in one call: arrays of shape (trials, control_steps, joints)."""
    cores = _core.simulate_batch(pitches, yaws, sim_params(physics), list(damaged))
    return [_result(core) for core in cores]


def serpenoid_tables(
    yaw_amplitude: float,
    pitch_amplitude: float,
    omega: float,
    phase: float,
    offset: float,
    physics: PhysicsConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """yaw = A sin(omega t + phase j); pitch = B sin(omega t + phase j + offset).

    t is the control step index, j the joint index. Returns (pitch, yaw).
    """
    t = np.arange(physics.control_steps, dtype=np.float64)[:, None]
    j = np.arange(physics.joints, dtype=np.float64)[None, :]
    arg = omega * t + phase * j
    yaw = yaw_amplitude * np.sin(arg)
    pitch = pitch_amplitude * np.sin(arg + offset)
    return np.ascontiguousarray(pitch), np.ascontiguousarray(yaw)


#: The reference sidewinding gait: A, B, omega, phase, offset.
REFERENCE_SERPENOID = (0.5, 0.25, 0.31416, 0.7, np.pi / 2)


def physics_settings(physics: PhysicsConfig) -> dict[str, object]:
    """What every result records about the physics: all settings and the ODE library."""
    out: dict[str, object] = asdict(physics)
    out["ode_version"] = _core.ode_version()
    out["ode_double_precision"] = _core.ode_double_precision()
    return out
