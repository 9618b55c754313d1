"""Smoke-sized evolve experiments shared by the evolution tests (each runs once)."""

from __future__ import annotations

from pathlib import Path

import pytest
from evolution_helpers import SMOKE, invoke


@pytest.fixture(scope="session")
def smoke_evolve(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("evolve") / "smoke"
    result = invoke("evolve", "--config", SMOKE, "--out", out, "--workers", "2", "--quiet")
    assert result.exit_code == 0, result.output
    return out
