"""Shared fixtures: the default physics, the reference gait, smoke-sized configs."""

from __future__ import annotations

from pathlib import Path

import pytest

from snakebot.config import PhysicsConfig
from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def physics() -> PhysicsConfig:
    return PhysicsConfig()


@pytest.fixture(scope="session")
def reference_tables(physics):
    return serpenoid_tables(*REFERENCE_SERPENOID, physics)


@pytest.fixture(scope="session")
def smoke_config_path() -> Path:
    return REPO / "experiments" / "smoke.yaml"
