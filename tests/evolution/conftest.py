"""Smoke-sized evolve and adapt experiments shared by the evolution tests (each runs once)."""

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


@pytest.fixture(scope="session")
def smoke_adapt(smoke_evolve, tmp_path_factory) -> Path:
    learned = invoke("learn-grammar", "--from", smoke_evolve)
    assert learned.exit_code == 0, learned.output
    out = tmp_path_factory.mktemp("adapt") / "smoke"
    result = invoke(
        "adapt",
        "--from",
        smoke_evolve,
        "--config",
        SMOKE,
        "--out",
        out,
        "--workers",
        "2",
        "--quiet",
    )
    assert result.exit_code == 0, result.output
    return out
