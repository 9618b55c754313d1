"""The compiled core: shapes, dtypes and bad inputs raise ValueError, never crash."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import snakebot
from snakebot import _core
from snakebot.physics import sim_params

STUB = Path(snakebot.__file__).with_name("_core.pyi")


@pytest.fixture()
def params(physics):
    return sim_params(physics)


def zeros(shape=(180, 14), dtype=np.float64):
    return np.zeros(shape, dtype=dtype)


def test_double_precision_and_version():
    assert _core.ode_double_precision() is True
    assert _core.ode_version().startswith("0.16")


def test_accepts_float64_tables(params):
    result = _core.simulate(zeros(), zeros(), params)
    assert result.valid and np.isfinite(result.fitness)


def test_accepts_read_only_views_without_copy(params, reference_tables):
    pitch, yaw = (t.copy() for t in reference_tables)
    pitch.flags.writeable = False
    yaw.flags.writeable = False
    assert (
        _core.simulate(pitch, yaw, params).fitness
        == _core.simulate(*reference_tables, params).fitness
    )


@pytest.mark.parametrize("shape", [(180, 13), (179, 14), (180,), (14, 180), (2, 180, 14)])
def test_wrong_shape(params, shape):
    with pytest.raises(ValueError, match=r"\(180, 14\)"):
        _core.simulate(zeros(shape), zeros(), params)


@pytest.mark.parametrize("dtype", [np.float32, np.int64, np.complex128])
def test_wrong_dtype(params, dtype):
    with pytest.raises(ValueError, match="float64"):
        _core.simulate(zeros(), zeros(dtype=dtype), params)


def test_non_contiguous(params):
    table = np.zeros((14, 180)).T
    with pytest.raises(ValueError, match="contiguous"):
        _core.simulate(table, zeros(), params)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_angles(params, bad):
    table = zeros()
    table[17, 3] = bad
    with pytest.raises(ValueError, match="finite"):
        _core.simulate(table, zeros(), params)


@pytest.mark.parametrize("joint", [-1, 14, 10**6])
def test_damaged_out_of_range(params, joint):
    with pytest.raises(ValueError, match="out of range"):
        _core.simulate(zeros(), zeros(), params, [joint])


def test_not_an_array(params):
    with pytest.raises((ValueError, TypeError)):
        _core.simulate("not an array", zeros(), params)


@pytest.mark.parametrize(
    "field, value",
    [
        ("substeps", 0),
        ("radius", -1.0),
        ("segments", 1),
        ("control_dt", float("nan")),
        ("erp", 2.0),
        ("iterations", 0),
    ],
)
def test_bad_settings(physics, field, value):
    params = sim_params(physics)
    bad = _core.SimParams()
    for name in dir(params):
        if not name.startswith("_") and name != "check":
            setattr(bad, name, getattr(params, name))
    setattr(bad, field, value)
    with pytest.raises(ValueError, match=field):
        bad.check()
    if field not in ("segments",):  # the table shape check comes first for segments
        with pytest.raises(ValueError, match=field):
            _core.simulate(zeros(), zeros(), bad)


def test_batch_matches_single(params, reference_tables):
    pitch, yaw = reference_tables
    pitches = np.stack([pitch, np.zeros_like(pitch), pitch])
    yaws = np.stack([yaw, np.zeros_like(yaw), yaw])
    batch = _core.simulate_batch(pitches, yaws, params)
    single = _core.simulate(pitch, yaw, params)
    assert [r.fitness for r in batch] == [single.fitness, batch[1].fitness, single.fitness]
    assert batch[1].fitness < 2


def test_batch_bad_shapes(params):
    with pytest.raises(ValueError, match="3-d"):
        _core.simulate_batch(zeros(), zeros(), params)
    with pytest.raises(ValueError, match="yaws"):
        _core.simulate_batch(zeros((2, 180, 14)), zeros((3, 180, 14)), params)


def test_ode_error_handler_raises_instead_of_aborting():
    message = _core.ode_error_self_test()
    assert "self-test of the error handler" in message
    assert "ODE error 7" in message


def test_recording_shapes(params, reference_tables):
    result = _core.simulate(*reference_tables, params, record=True)
    assert result.recorded
    assert result.trajectory(15).shape == (181, 15, 3)
    assert result.ground_contacts(15).shape == (181, 15)
    assert result.joint_angles(15).shape == (181, 14, 2)
    unrecorded = _core.simulate(*reference_tables, params)
    assert not unrecorded.recorded


#: PhysicsConfig fields the core calls otherwise (snakebot.physics.sim_params).
CORE_NAMES = {"ode_seed": "seed"}


CORE_ENUMS = (_core.Solver, _core.RollingModel, _core.FrictionDirections, _core.DamageMode)


def plain(value):
    """A core enum member as the config spells it (Solver.QUICKSTEP: 'quickstep')."""
    return value.name.lower() if isinstance(value, CORE_ENUMS) else value


def core_fields(params) -> dict:
    names = [n for n in dir(params) if not n.startswith("_") and not callable(getattr(params, n))]
    return {n: plain(getattr(params, n)) for n in names}


def stub_defaults() -> dict:
    """The defaults _core.pyi gives SimParams: 'RollingModel.TORQUE' as 'torque'."""
    import ast

    tree = ast.parse(STUB.read_text())
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "SimParams"]
    out = {}
    for item in cls.body:
        if isinstance(item, ast.AnnAssign):
            assert item.value is not None, f"_core.pyi: SimParams.{item.target.id} has no default"
            value = item.value
            out[item.target.id] = (
                value.attr.lower() if isinstance(value, ast.Attribute) else ast.literal_eval(value)
            )
    return out


def test_every_layer_has_the_same_physics_defaults():
    """One set of physics defaults in five places, field by field: the C++ SimParams as
    the binding exposes it, the stub _core.pyi, PhysicsConfig, and sim_params of it
    (which sets every field, so the header must tell the truth only for direct users)."""
    import dataclasses

    from snakebot.config import PhysicsConfig
    from snakebot.physics import TABLE_FIELDS, sim_params

    # The fields that shape the angle tables stay in Python (snakebot.gp.phenotype).
    config = {
        CORE_NAMES.get(f.name, f.name): getattr(PhysicsConfig(), f.name)
        for f in dataclasses.fields(PhysicsConfig)
        if f.name not in TABLE_FIELDS
    }
    core = core_fields(_core.SimParams())
    converted = core_fields(sim_params(PhysicsConfig()))
    stub = stub_defaults()
    assert len(config) >= 26
    assert set(core) == set(config) == set(converted) == set(stub)
    for name, value in config.items():
        assert core[name] == value, ("cpp/snakebot_sim.hpp", name, core[name], value)
        assert stub[name] == value, ("snakebot/_core.pyi", name, stub[name], value)
        assert converted[name] == value, ("sim_params", name, converted[name], value)
        assert type(core[name]) is type(value), name  # 1 is not 1.0 to a reader of the stub


def binding_defaults(function) -> dict:
    """The keyword defaults of a bound function, from the signature pybind11 writes
    (``damaged: collections.abc.Sequence[...] = [], record: bool = False``)."""
    import ast
    import re

    signature = function.__doc__.splitlines()[0]
    pairs = re.findall(r"(\w+): [^=,]+ = ([^,)]+)", signature)
    return {name: ast.literal_eval(default.strip()) for name, default in pairs}


def test_the_stub_has_the_bindings_keyword_defaults():
    import ast

    tree = ast.parse(STUB.read_text())
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    for name in ("simulate", "simulate_batch"):
        args = functions[name].args
        named = args.args[len(args.args) - len(args.defaults) :]
        stub = {a.arg: ast.literal_eval(d) for a, d in zip(named, args.defaults, strict=True)}
        bound = binding_defaults(getattr(_core, name))
        assert bound and stub == bound, name
