"""The Snakebot in MuJoCo (snakebot.mujoco_engine): the mapping of the body, what a
damaged joint does, the servo, the stops, determinism, and agreement with ODE where
it must hold. Skipped where MuJoCo is not installed, but for the error that says how
to install it."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys

import numpy as np
import pytest
from click.testing import CliRunner
from snakegp.main import main

import snakebot
from snakebot import mujoco_engine
from snakebot.config import ExperimentConfig, PhysicsConfig
from snakebot.errors import ConfigError, ExecutionError
from snakebot.fidelity import Fidelity, full_fidelity, measure, with_engine
from snakebot.gp import genotype_from_sexprs, recorded_trial
from snakebot.physics import REFERENCE_SERPENOID, record, serpenoid_tables

needs_mujoco = pytest.mark.skipif(not mujoco_engine.available(), reason="MuJoCo not installed")

#: Short trials: every mapping property shows within a second or two of motion.
SHORT = PhysicsConfig(control_steps=40)


def with_damage(physics: PhysicsConfig, mode: str) -> PhysicsConfig:
    """``physics`` whose damaged joints are ``mode`` (limp, held, locked): the one place
    a test sets the damage mode, which the engine reads as getattr(physics, "damage_mode")."""
    return dataclasses.replace(physics, damage_mode=mode)  # type: ignore[call-arg]


def posture(physics: PhysicsConfig, pitch: float = 0.0, yaw: float = 0.0) -> tuple:
    shape = (physics.control_steps, physics.joints)
    return np.full(shape, pitch), np.full(shape, yaw)


def compiled(physics: PhysicsConfig, damaged=()):
    import mujoco

    return mujoco.MjModel.from_xml_string(mujoco_engine.model_xml(physics, damaged))


def digest(rec) -> str:
    h = hashlib.sha256()
    for array in (rec.trajectory, rec.ground_contacts, rec.joint_angles):
        h.update(np.ascontiguousarray(array).tobytes())
    r = rec.result
    h.update(repr((r.fitness, r.dx, r.dy, r.direction_deg, r.valid, r.physics_steps)).encode())
    return h.hexdigest()


@needs_mujoco
def test_the_body_is_the_configs():
    physics = PhysicsConfig(segments=6, radius=0.04, mass=0.2, angle_limit=0.5)
    model = compiled(physics)
    assert model.nbody == 1 + 6 and model.njnt == 1 + 2 * 5 and model.nu == 2 * 5
    spheres = [model.geom(f"g{i}") for i in range(6)]
    assert all(g.size[0] == pytest.approx(0.04) for g in spheres)
    assert [model.body(f"s{i}").mass[0] for i in range(6)] == pytest.approx([0.2] * 6)
    hinge = model.joint("yaw2")
    assert tuple(hinge.range) == pytest.approx((-0.5, 0.5)) and hinge.pos[0] == pytest.approx(-0.04)
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # straight along x, resting on the ground, neighbours touching
    assert data.xpos[1:, 0] == pytest.approx(0.08 * np.arange(6))
    assert data.xpos[1:, 2] == pytest.approx([0.04] * 6)
    act = model.actuator("pitch4")
    assert tuple(act.forcerange) == pytest.approx((-1.0, 1.0))
    # servo: force = kv (gain (target - q) - qdot)
    kv = mujoco_engine.servo_kv(physics, mujoco_engine.MujocoSettings())
    assert act.gainprm[0] == pytest.approx(10 * kv) and act.biasprm[2] == pytest.approx(-kv)


@needs_mujoco
def test_both_engines_bend_the_same_way():
    """A held posture of the tail's joints gives the same shape in both engines: the axes
    and the signs of the angles are ODE's. (Loads the servos can carry: bending the
    middle of a body lying on the ground takes more than max_torque in both.)"""
    physics = dataclasses.replace(SHORT, control_steps=20, solver="step")
    pitch, yaw = posture(physics)
    yaw[:, 10:] = 0.3
    pitch[:, 13] = 0.2
    ode = record(pitch, yaw, physics)
    mj = mujoco_engine.record(pitch, yaw, physics)
    # Within the compliance of MuJoCo's servo under the ground's friction (a damper
    # with a spring kv x gain, where ODE's motor is a velocity constraint); a mirrored
    # axis would put the tail 0.3 m and the angles 0.6 rad apart.
    assert mj.joint_angles[-1] == pytest.approx(ode.joint_angles[-1], abs=0.1)
    assert np.abs(mj.trajectory[-1] - ode.trajectory[-1]).max() < 0.1


@needs_mujoco
def test_the_servo_reaches_its_target():
    physics = SHORT
    pitch, yaw = posture(physics)
    yaw[:, 13] = 0.4
    pitch[:, 12] = 0.2
    yaw[:, 1] = -2.0  # beyond the stops: clamped to the limit
    rec = mujoco_engine.record(pitch, yaw, physics)
    final = rec.joint_angles[-1]
    assert final[13, 1] == pytest.approx(0.4, abs=0.01)
    assert final[12, 0] == pytest.approx(0.2, abs=0.02)
    assert final[1, 1] == pytest.approx(-physics.angle_limit, abs=0.02)


@needs_mujoco
def test_a_limp_joint_moves_under_load_a_locked_one_does_not_and_the_stops_hold():
    physics = SHORT
    pitch, yaw = serpenoid_tables(*REFERENCE_SERPENOID, physics)
    pitch, yaw = 3 * pitch, 3 * yaw  # driven against the stops
    limp = mujoco_engine.record(pitch, yaw, with_damage(physics, "limp"), damaged=[7])
    swing = np.ptp(limp.joint_angles[:, 7], axis=0)
    assert swing.max() > 0.2
    # the stops hold for a limp joint and for driven ones (MuJoCo's soft limits)
    assert np.abs(limp.joint_angles).max() < physics.angle_limit + 0.03
    import mujoco

    locked_physics = with_damage(physics, "locked")
    model = compiled(locked_physics, [7])
    assert model.njnt == 1 + 2 * 13 and model.nu == 2 * 13
    data = mujoco.MjData(model)
    worst = 0.0
    for t in range(physics.control_steps):
        data.ctrl[:] = np.delete(np.stack([yaw[t], pitch[t]], axis=1), 7, axis=0).ravel()
        mujoco.mj_step(model, data, nstep=40)
        # segments 7 and 8 turn as one body
        worst = max(worst, float(np.abs(data.xquat[8] - data.xquat[9]).max()))
    assert worst < 1e-9
    locked = mujoco_engine.record(pitch, yaw, locked_physics, damaged=[7])
    assert not locked.joint_angles[:, 7].any()
    held = mujoco_engine.record(pitch, yaw, with_damage(physics, "held"), damaged=[7])
    assert np.abs(held.joint_angles[:, 7]).max() < 0.1


@needs_mujoco
def test_the_damage_mode_of_a_config_without_one_is_limp():
    class Old:  # a PhysicsConfig of before damage_mode
        pass

    assert mujoco_engine.damage_mode(Old()) == "limp"  # type: ignore[arg-type]
    assert mujoco_engine.damage_mode(with_damage(SHORT, "locked")) == "locked"


@needs_mujoco
def test_a_mujoco_trial_is_deterministic():
    pitch, yaw = serpenoid_tables(*REFERENCE_SERPENOID, SHORT)
    first = mujoco_engine.record(pitch, yaw, SHORT, damaged=[4])
    second = mujoco_engine.record(pitch, yaw, SHORT, damaged=[4])
    assert digest(first) == digest(second)
    again = mujoco_engine.simulate(pitch, yaw, SHORT, damaged=[4])
    assert again == first.result  # cpu_seconds is not compared


@needs_mujoco
def test_a_body_at_rest_stays_at_rest():
    pitch, yaw = posture(SHORT)
    result = mujoco_engine.simulate(pitch, yaw, SHORT)
    assert result.valid and result.fitness < 0.01 and result.direction_class == "stationary"


@pytest.mark.parametrize(
    "gait, damaged, ode_class",
    [("serpenoid", (), "sidewinding"), ("limp", tuple(range(14)), "stationary")],
)
@needs_mujoco
def test_the_engines_agree_on_reference_gaits(gait, damaged, ode_class):
    """The serpenoid sidewinds in both, within 15% of ODE's fitness (MuJoCo's servo is a
    damper, slower than ODE's velocity constraint: docs/physics.md); a limp body lies
    still in both. One heading each, ODE at its reference step."""
    steps = 180 if gait == "serpenoid" else 60  # a limp body lies still from the start
    physics = dataclasses.replace(PhysicsConfig(), solver="step", control_steps=steps)
    pitch, yaw = serpenoid_tables(*REFERENCE_SERPENOID, physics)
    got = {}
    for engine in ("ode", "mujoco"):
        trial = recorded_trial(Fidelity("one", physics, engine=engine), pitch, yaw, damaged)
        got[engine] = trial
    assert got["ode"].gait == got["mujoco"].gait == ode_class
    ode, mj = got["ode"].result.fitness, got["mujoco"].result.fitness
    if ode_class == "stationary":
        assert max(ode, mj) < 1.0
    else:
        assert abs(mj - ode) <= 0.15 * ode


@needs_mujoco
def test_measure_in_mujoco_is_the_engines_mean_of_the_configs_trials():
    config = ExperimentConfig(physics=dataclasses.replace(SHORT, control_steps=20))
    program = ("(sin time)", "(cos time)")
    fitness = snakebot.measure(program, config, engine="mujoco")
    fidelity = with_engine(full_fidelity(config), "mujoco")
    genotype = genotype_from_sexprs(*program)
    from snakebot.gp import angle_tables

    pitch, yaw = angle_tables(genotype, config.physics)
    (expected,) = measure(fidelity, pitch[None], yaw[None], ())
    assert fitness == expected.fitness > 0
    assert fitness != snakebot.measure(program, config)
    with pytest.raises(ConfigError, match="engine must be one of ode, mujoco"):
        snakebot.measure(program, config, engine="bullet")


@needs_mujoco
def test_the_engine_is_in_the_cache_salt_only_when_it_is_not_ode():
    ode = Fidelity("full", SHORT)
    assert b"engine" not in ode.cache_salt(())
    assert ode.cache_salt(()) != with_engine(ode, "mujoco").cache_salt(())


@needs_mujoco
def test_simulate_engine_mujoco_prints_the_trial():
    runner = CliRunner()
    args = [
        "simulate",
        "--engine",
        "mujoco",
        "--serpenoid",
        "0.5,0.25,0.31416,0.7,1.5708",
        "--set",
        "physics.control_steps=20",
        "--set",
        "fidelity.trials=1",
        "--json",
    ]
    result = runner.invoke(main, args)
    assert result.exit_code == 0, result.output
    out = json.loads(result.output)
    assert out["engine"]["name"] == "mujoco" and out["fidelity"]["engine"] == "mujoco"
    assert out["valid"] and out["fitness"] > 0
    again = json.loads(runner.invoke(main, args).output)
    assert again["fitness"] == out["fitness"]


def test_without_mujoco_the_error_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    assert not mujoco_engine.available()
    with pytest.raises(ExecutionError, match=r"pip install 'snakegp\[mujoco\]'"):
        mujoco_engine.require()
    result = CliRunner().invoke(
        main, ["simulate", "--engine", "mujoco", "--serpenoid", "0.5,0.25,0.31416,0.7,1.5708"]
    )
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install 'snakegp[mujoco]'" in lines[0], lines


@needs_mujoco
def test_an_unstable_trial_is_invalid_with_mujocos_warning_and_writes_no_log(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    physics = dataclasses.replace(SHORT, control_steps=20)
    pitch, yaw = serpenoid_tables(*REFERENCE_SERPENOID, physics)
    # a damper far too stiff for the step: the clamped servo chatters and blows up
    unstable = mujoco_engine.MujocoSettings(timestep=0.0025, servo_kv=3.0)
    result = mujoco_engine.simulate(pitch, yaw, physics, settings=unstable)
    assert not result.valid and result.fitness == 0
    assert result.reason.startswith("MuJoCo: ") and "unstable" in result.reason
    assert list(tmp_path.iterdir()) == []
