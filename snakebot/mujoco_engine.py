"""The Snakebot in MuJoCo: the same body, generated from the same PhysicsConfig.

A second engine with its own contact model and integrator, for a second opinion on
a gait (docs/physics.md, "The body in MuJoCo"): the angle tables that drive the ODE
core drive this model at the same 50 ms control rate, and a trial gives a
:class:`snakebot.physics.TrialResult` (and a :class:`snakebot.physics.Recording`)
measured as the core measures its own. MuJoCo is an optional extra
(``pip install 'snakegp[mujoco]'``): it is imported when a trial runs, never at
import time, so nothing else in snakegp needs it.

The body is one kinematic tree: segment 0 (the head) carries a free joint, and
segment j + 1 is the child of segment j, joined at their contact point by two
hinges in one body (MuJoCo composes a body's joints in order, so the first axis
is fixed to the parent and the second to the child: ODE's universal joint,
exactly, without an intermediate body of invented mass).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from snakebot.config import PhysicsConfig
from snakebot.errors import ExecutionError
from snakebot.physics import Recording, TrialResult, check_damaged

#: MuJoCo's reference step (160 per control step of 50 ms). The servo's damping is
#: tied to it (below); at this step the reference serpenoid is within 7% of the ideal
#: velocity servo's limit (docs/physics.md, "The body in MuJoCo").
TIMESTEP_S = 0.0003125
#: The servo's damping kv relaxes the tail segment's velocity error in this many steps
#: (kv = I_tail / (SERVO_RELAX_STEPS x timestep)). ODE's motor reaches its target
#: velocity within one step; MuJoCo's clamped actuator force loses its implicit
#: derivative while clamped, and it chatters once kv x timestep / I_tail nears 2.
SERVO_RELAX_STEPS = 1.1
#: Damping ratio of contacts and stops (MuJoCo's solref): critically damped, as
#: ODE's contacts are (overdamped) at the project's settings.
DAMPRATIO = 1.0
INSTALL_HINT = "pip install 'snakegp[mujoco]' (or scripts/setup.sh --test)"


@dataclass(frozen=True)
class MujocoSettings:
    """MuJoCo's own numerics; the physics comes from the PhysicsConfig."""

    timestep: float = TIMESTEP_S
    #: N m s / rad; None: from the tail's inertia and the timestep (SERVO_RELAX_STEPS).
    servo_kv: float | None = None

    def substeps(self, physics: PhysicsConfig) -> int:
        """MuJoCo steps per control step of ``physics`` (at least one)."""
        return max(1, round(physics.control_dt / self.timestep))


def available() -> bool:
    """Whether MuJoCo can be imported."""
    try:
        _mujoco()
    except ExecutionError:
        return False
    return True


def require() -> None:
    """Raise a one-line ExecutionError saying how to install MuJoCo unless it imports."""
    _mujoco()


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:
        raise ExecutionError(f"the MuJoCo engine needs MuJoCo: {INSTALL_HINT}") from None
    _quiet_warnings(mujoco)
    return mujoco


@functools.cache
def _quiet_warnings(mujoco: Any) -> None:
    # MuJoCo's default warning handler prints and appends to MUJOCO_LOG.TXT in the current
    # directory; here a warning makes the trial invalid with the warning as its reason
    # (_unsound reads the counters, which MuJoCo keeps whatever the handler).
    mujoco.set_mju_user_warning(_ignore)


def _ignore(_message: str) -> None:
    pass


def version() -> str:
    """The installed MuJoCo's version (an ExecutionError if it is not installed)."""
    return str(_mujoco().__version__)


def damage_mode(physics: PhysicsConfig) -> str:
    """What a damaged joint does (limp, held, locked); limp where the config predates it."""
    return str(getattr(physics, "damage_mode", "limp"))


def tail_inertia(physics: PhysicsConfig) -> float:
    """The last segment's moment of inertia about its joint: the smallest a servo drives."""
    m, r = physics.mass, physics.radius
    return 0.4 * m * r * r + m * r * r


def servo_kv(physics: PhysicsConfig, settings: MujocoSettings) -> float:
    """The servos' velocity gain: the settings' own, or the one that lets the tail
    segment's servo relax in SERVO_RELAX_STEPS MuJoCo steps."""
    if settings.servo_kv is not None:
        return settings.servo_kv
    return tail_inertia(physics) / (SERVO_RELAX_STEPS * settings.timestep)


def contact_timeconst(physics: PhysicsConfig, settings: MujocoSettings) -> float:
    """MuJoCo's contact time constant from ODE's soft contact (contact_erp and
    contact_cfm at ODE's step h make a spring k = erp / (h cfm) and a damper
    c = (1 - erp) / cfm, overdamped, relaxing with c / k = h (1 - erp) / erp);
    at least two MuJoCo steps, which MuJoCo requires."""
    h = physics.control_dt / physics.substeps
    erp = physics.contact_erp
    tc = h * (1 - erp) / erp if erp > 0 else 1.0
    return max(tc, 2 * settings.timestep)


def _f(value: float) -> str:
    return repr(float(value))


def model_xml(
    physics: PhysicsConfig,
    damaged: Sequence[int] = (),
    settings: MujocoSettings = MujocoSettings(),
) -> str:
    """The MJCF of the Snakebot under ``physics`` with joints ``damaged`` (their
    segment indices) doing what ``damage_mode(physics)`` says: limp (no actuator;
    the stops hold), held (actuated, driven to 0) or locked (no hinges: the child
    segment is welded to its parent, rigid in the straight pose)."""
    p = physics
    mode = damage_mode(p)
    broken = set(check_damaged(damaged, p))
    r, limit = p.radius, p.angle_limit
    rolling = p.rolling_model != "none" and p.rolling_friction > 0
    friction = f"{_f(p.friction_mu)} 0 {_f(p.rolling_friction)}"
    solref = f"{_f(contact_timeconst(p, settings))} {_f(DAMPRATIO)}"
    # Non-adjacent segments collide with each other (adjacent ones are parent and child,
    # which MuJoCo never collides), or only with the ground.
    bits = 'contype="1" conaffinity="1"' if p.self_collision else 'contype="1" conaffinity="2"'
    h = p.initial_heading
    quat = f"{_f(math.cos(h / 2))} 0 0 {_f(math.sin(h / 2))}"
    body = []
    for i in range(p.segments):
        if i == 0:
            body.append(f'<body name="s0" pos="0 0 {_f(r)}" quat="{quat}"><freejoint name="root"/>')
        else:
            j = i - 1
            body.append(f'<body name="s{i}" pos="{_f(2 * r)} 0 0">')
            if not (j in broken and mode == "locked"):
                # ODE's angles are body 1's rotation relative to body 2 (its rates are
                # axis . (w1 - w2)): the child turns about the negative axes here.
                for name, axis in ((f"yaw{j}", "0 0 -1"), (f"pitch{j}", "0 -1 0")):
                    body.append(
                        f'<joint name="{name}" type="hinge" pos="{_f(-r)} 0 0" axis="{axis}" '
                        f'limited="true" range="{_f(-limit)} {_f(limit)}"/>'
                    )
        body.append(
            f'<geom name="g{i}" type="sphere" size="{_f(r)}" mass="{_f(p.mass)}" condim="3" '
            f'friction="{friction}" {bits}/>'
        )
    body.append("</body>" * p.segments)
    kv = servo_kv(p, settings)
    kp = kv * p.servo_gain
    tau = _f(p.max_torque)
    actuators = []
    for j in range(p.joints):
        if j in broken and mode != "held":
            continue
        for name in (f"yaw{j}", f"pitch{j}"):
            # force = kv (gain (target - q) - qdot), clamped: ODE's motor velocity
            # gain (target - q) reached through a damper kv, with FMax = max_torque.
            actuators.append(
                f'<general name="{name}" joint="{name}" gainprm="{_f(kp)}" biastype="affine" '
                f'biasprm="0 {_f(-kp)} {_f(-kv)}" forcelimited="true" '
                f'forcerange="{_f(-p.max_torque)} {tau}"/>'
            )
    cone = "elliptic" if p.friction_directions == "slip" else "pyramidal"
    return (
        '<mujoco model="snakebot"><compiler angle="radian" autolimits="true"/>'
        f'<option timestep="{_f(settings.timestep)}" gravity="0 0 {_f(-p.gravity)}" '
        f'integrator="implicitfast" cone="{cone}"/>'
        f'<default><geom solref="{solref}"/><joint solreflimit="{solref}"/></default>'
        '<worldbody><geom name="ground" type="plane" size="0 0 1" '
        f'condim="{6 if rolling else 3}" friction="{friction}" contype="2" conaffinity="1"/>'
        + "".join(body)
        + "</worldbody><actuator>"
        + "".join(actuators)
        + "</actuator></mujoco>"
    )


@functools.lru_cache(maxsize=32)
def _model(physics: PhysicsConfig, damaged: tuple[int, ...], settings: MujocoSettings) -> Any:
    mujoco = _mujoco()
    return mujoco.MjModel.from_xml_string(model_xml(physics, damaged, settings))


@dataclass
class _Trial:
    result: TrialResult
    trajectory: np.ndarray
    ground_contacts: np.ndarray
    joint_angles: np.ndarray


def _run(
    pitch: np.ndarray,
    yaw: np.ndarray,
    physics: PhysicsConfig,
    damaged: Sequence[int],
    settings: MujocoSettings,
    keep: bool,
) -> _Trial:
    mujoco = _mujoco()
    p = physics
    shape = (p.control_steps, p.joints)
    pitch = np.asarray(pitch, dtype=np.float64)
    yaw = np.asarray(yaw, dtype=np.float64)
    if pitch.shape != shape or yaw.shape != shape:
        raise ValueError(f"angle tables must have shape {shape}, got {pitch.shape}, {yaw.shape}")
    if not (np.isfinite(pitch).all() and np.isfinite(yaw).all()):
        raise ValueError("angle tables must be finite")
    broken = check_damaged(damaged, p)
    model = _model(p, broken, settings)
    data = mujoco.MjData(model)
    mode = damage_mode(p)
    # Actuator k drives joint act_joint[k], its pitch axis where act_pitch[k].
    names = [model.actuator(k).name for k in range(model.nu)]
    act_pitch = np.array([n.startswith("pitch") for n in names], dtype=bool)
    act_joint = np.array(
        [int(n.removeprefix("pitch").removeprefix("yaw")) for n in names], dtype=np.int64
    )
    held = np.array([mode == "held" and j in broken for j in act_joint], dtype=bool)
    limited = (
        np.clip(pitch, -p.angle_limit, p.angle_limit),
        np.clip(yaw, -p.angle_limit, p.angle_limit),
    )
    targets = np.where(act_pitch, limited[0][:, act_joint], limited[1][:, act_joint])
    targets[:, held] = 0.0
    bodies = np.array([model.body(f"s{i}").id for i in range(p.segments)])
    ground = model.geom("ground").id
    # The ground is geom 0 and the spheres come after it: the other geom of a ground
    # contact is the larger id.
    segment_of = np.zeros(model.ngeom, dtype=np.int64)
    for i in range(p.segments):
        segment_of[model.geom(f"g{i}").id] = i
    qadr = np.full((p.joints, 2), -1, dtype=np.int64)  # (pitch, yaw) as the core records
    for j in range(p.joints):
        for axis, name in ((0, f"pitch{j}"), (1, f"yaw{j}")):
            try:
                qadr[j, axis] = model.jnt_qposadr[model.joint(name).id]
            except KeyError:  # a locked joint has no hinges: its angles are 0
                pass
    substeps = settings.substeps(p)
    samples = p.control_steps + 1
    trajectory = np.zeros((samples, p.segments, 3)) if keep else np.zeros((0, p.segments, 3))
    contacts = np.zeros((samples, p.segments), dtype=bool)
    angles = np.zeros((samples, p.joints, 2))

    def snapshot(k: int) -> None:
        trajectory[k] = data.xpos[bodies]
        present = qadr >= 0
        angles[k][present] = data.qpos[qadr[present]]

    cpu_start = time.thread_time()
    mujoco.mj_forward(model, data)
    start = data.xpos[bodies].mean(axis=0)
    axis_c, axis_s = _axis_terms(data.xpos[bodies])
    if keep:
        snapshot(0)
    valid, reason = True, ""
    for t in range(p.control_steps):
        data.ctrl[:] = targets[t]
        if keep:
            # Ground contacts during the control step, as the core records them.
            for _ in range(substeps):
                mujoco.mj_step(model, data)
                pairs = data.contact.geom
                touching = pairs[(pairs == ground).any(axis=1)].max(axis=1)
                contacts[t + 1, segment_of[touching]] = True
        else:
            mujoco.mj_step(model, data, nstep=substeps)
        reason = _unsound(mujoco, model, data, bodies, p.max_speed)
        if reason:
            valid = False
            break
        dc, ds = _axis_terms(data.xpos[bodies])
        axis_c += dc
        axis_s += ds
        if keep:
            snapshot(t + 1)
    end = data.xpos[bodies].mean(axis=0)
    cpu = time.thread_time() - cpu_start
    steps = substeps * (t + 1)
    if not valid:
        result = TrialResult(
            fitness=0.0,
            displacement_m=0.0,
            dx=0.0,
            dy=0.0,
            direction_deg=0.0,
            valid=False,
            reason=reason,
            physics_steps=steps,
            cpu_seconds=cpu,
        )
    else:
        dx, dy = float(end[0] - start[0]), float(end[1] - start[1])
        displacement = math.hypot(dx, dy)
        fitness = 100.0 * displacement / (2.0 * p.body_length)
        result = TrialResult(
            fitness=fitness,
            displacement_m=displacement,
            dx=dx,
            dy=dy,
            direction_deg=_direction(dx, dy, displacement, axis_c, axis_s),
            valid=True,
            reason="",
            physics_steps=steps,
            cpu_seconds=cpu,
        )
    return _Trial(result, trajectory, contacts, angles)


def _axis_terms(positions: np.ndarray) -> tuple[float, float]:
    # Doubled-angle terms of the head-minus-tail axis (an axis has no sign), as the core
    # sums them.
    ax = float(positions[0, 0] - positions[-1, 0])
    ay = float(positions[0, 1] - positions[-1, 1])
    length2 = ax * ax + ay * ay
    if length2 <= 0:
        return 0.0, 0.0
    return (ax * ax - ay * ay) / math.sqrt(length2), 2 * ax * ay / math.sqrt(length2)


def _direction(dx: float, dy: float, displacement: float, c: float, s: float) -> float:
    """The angle between the displacement and the mean body axis, in [0, 90] degrees."""
    if not displacement > 0:
        return 0.0
    axis = 0.5 * math.atan2(s, c)
    delta = math.fmod(abs(math.atan2(dy, dx) - axis), math.pi)
    if delta > math.pi / 2:
        delta = math.pi - delta
    return math.degrees(delta)


def _unsound(mujoco: Any, model: Any, data: Any, bodies: np.ndarray, max_speed: float) -> str:
    """Why the state is unsound (empty when it is sound). MuJoCo resets a simulation
    whose accelerations blow up and says so in its warnings: such a trial is invalid."""
    for name, kind in mujoco.mjtWarning.__members__.items():
        if name != "mjNWARNING" and data.warning[int(kind)].number > 0:
            text = mujoco.mju_warningText(kind, int(data.warning[int(kind)].lastinfo))
            return f"MuJoCo: {text}"
    if not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
        return "non-finite state"
    # Linear velocity of each sphere's centre: cvel is (angular, linear) about the
    # tree's centre of mass.
    com = data.subtree_com[model.body_rootid[bodies]]
    w, v = data.cvel[bodies, :3], data.cvel[bodies, 3:]
    speed = np.linalg.norm(v + np.cross(w, data.xpos[bodies] - com), axis=1)
    if speed.max() > max_speed:
        k = int(speed.argmax())
        return f"segment {k} exploded (speed {speed[k]:.6f} m/s)"
    return ""


def simulate(
    pitch: np.ndarray,
    yaw: np.ndarray,
    physics: PhysicsConfig,
    damaged: Sequence[int] = (),
    settings: MujocoSettings = MujocoSettings(),
) -> TrialResult:
    """One trial of the tables in MuJoCo: :func:`snakebot.physics.simulate`'s result."""
    return _run(pitch, yaw, physics, damaged, settings, keep=False).result


def record(
    pitch: np.ndarray,
    yaw: np.ndarray,
    physics: PhysicsConfig,
    damaged: Sequence[int] = (),
    settings: MujocoSettings = MujocoSettings(),
) -> Recording:
    """One trial in MuJoCo with every segment's position, ground contacts (any during
    each control step) and joint angles: :func:`snakebot.physics.record`'s recording."""
    trial = _run(pitch, yaw, physics, damaged, settings, keep=True)
    return Recording(trial.result, trial.trajectory, trial.ground_contacts, trial.joint_angles)


def simulate_batch(
    pitches: np.ndarray,
    yaws: np.ndarray,
    physics: PhysicsConfig,
    damaged: Sequence[int] = (),
    settings: MujocoSettings = MujocoSettings(),
) -> list[TrialResult]:
    """Many trials: arrays of shape (trials, control_steps, joints)."""
    return [simulate(p, y, physics, damaged, settings) for p, y in zip(pitches, yaws, strict=True)]
