"""A healthy smoke experiment with its learned grammar, made once; tests work on copies."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hardening_helpers import SMOKE, run


@pytest.fixture(scope="session")
def healthy_master(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("hardening") / "h"
    result = run("evolve", "--config", SMOKE, "--out", out, "--workers", "1", "--quiet")
    assert result.exit_code == 0, result.output
    assert run("learn-grammar", "--from", out, "-q").exit_code == 0
    return out


@pytest.fixture
def healthy(healthy_master, tmp_path) -> Path:
    """A copy of the healthy experiment that a test may change."""
    copy = tmp_path / "h"
    shutil.copytree(healthy_master, copy)
    return copy
