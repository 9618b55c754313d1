"""The limits a config declares beside its physics fields are the C++ core's own
(cpp/snakebot_sim.cpp, check_params): probed at each end of each range, and just
beyond it, the config and the core accept and refuse the same values."""

from __future__ import annotations

import math

import pytest

from snakebot import _core
from snakebot.config import PhysicsConfig, field_limits

#: Config fields the core names otherwise.
CORE_NAMES = {"ode_seed": "seed"}


def _core_accepts(name: str, value: float) -> bool:
    params = _core.SimParams()
    try:
        setattr(params, CORE_NAMES.get(name, name), value)
        params.check()
    except (ValueError, TypeError, OverflowError):
        return False
    return True


def _probes(value: float, integer: bool) -> list[float]:
    """``value`` and its neighbours: the next integers, or the next doubles."""
    if integer:
        return [value - 1, value, value + 1]
    return [math.nextafter(value, -math.inf), value, math.nextafter(value, math.inf)]


@pytest.mark.parametrize("name", sorted(field_limits(PhysicsConfig)))
def test_physics_limits_are_the_cores(name):
    limits = field_limits(PhysicsConfig)[name]
    integer = isinstance(getattr(PhysicsConfig(), name), int)
    ends = [end for end in (limits.low, limits.high) if end is not None]
    assert ends, name
    for end in ends:
        for value in _probes(int(end) if integer else float(end), integer):
            assert limits.holds(value) == _core_accepts(name, value), (name, value)


def test_every_physics_number_the_core_checks_has_limits():
    numbers = {
        name
        for name, value in vars(PhysicsConfig()).items()
        if isinstance(value, int | float) and not isinstance(value, bool)
    }
    # gravity: the core asks only that it be finite, which every float key is
    assert numbers - set(field_limits(PhysicsConfig)) == {"gravity"}
