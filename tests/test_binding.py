"""The compiled core: shapes, dtypes and bad inputs raise ValueError, never crash."""

from __future__ import annotations

import numpy as np
import pytest

from snakebot import _core
from snakebot.physics import sim_params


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


def test_the_core_defaults_are_the_python_defaults():
    """The core's SimParams defaults (cpp/snakebot_sim.hpp) are PhysicsConfig's: one set
    of defaults, whichever layer a caller starts from (sim_params always sets every
    field, so this is about the C++ header telling the truth)."""
    from snakebot.config import PhysicsConfig
    from snakebot.physics import sim_params

    core, python = _core.SimParams(), sim_params(PhysicsConfig())
    names = [n for n in dir(core) if not n.startswith("_") and not callable(getattr(core, n))]
    assert len(names) >= 25
    for name in names:
        assert getattr(core, name) == getattr(python, name), name
