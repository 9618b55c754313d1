"""benchmarks/champion_check.py: its checks, the MuJoCo column among them."""

from __future__ import annotations

from benchmark_helpers import load_benchmark

from snakebot.config import PhysicsConfig
from snakebot.fidelity import REFERENCE_HEADINGS_DEG


def load():
    return load_benchmark("champion_check")


def test_the_mujoco_column_is_the_physics_in_mujoco_at_the_reference_headings():
    physics = PhysicsConfig()
    named = load().checks(physics)
    mujoco = named["MuJoCo"]
    assert mujoco.engine == "mujoco" and mujoco.physics == physics
    assert mujoco.headings_deg == REFERENCE_HEADINGS_DEG and mujoco.aggregate == "mean"
    assert all(f.engine == "ode" for name, f in named.items() if name != "MuJoCo")
    assert "MuJoCo" not in load().checks(physics, engines=False)
