"""benchmarks/champion_check.py: its checks, the MuJoCo column among them."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from snakebot.config import PhysicsConfig
from snakebot.fidelity import REFERENCE_HEADINGS_DEG

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "champion_check.py"


def load():
    spec = importlib.util.spec_from_file_location("champion_check", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_mujoco_column_is_the_physics_in_mujoco_at_the_reference_headings():
    physics = PhysicsConfig()
    named = load().checks(physics)
    mujoco = named["MuJoCo"]
    assert mujoco.engine == "mujoco" and mujoco.physics == physics
    assert mujoco.headings_deg == REFERENCE_HEADINGS_DEG and mujoco.aggregate == "mean"
    assert all(f.engine == "ode" for name, f in named.items() if name != "MuJoCo")
    assert "MuJoCo" not in load().checks(physics, engines=False)
