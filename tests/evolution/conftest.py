"""Smoke-sized evolve experiments shared by the evolution tests (each runs once)."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest
from click.testing import CliRunner

from cli.main import main

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "experiments" / "smoke.yaml"


def invoke(*args: str):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def store_rows(directory: Path) -> dict[str, list[tuple]]:
    """Everything the store says about results (not wall times)."""
    db = sqlite3.connect(directory / "store.sqlite")
    try:
        return {
            "runs": db.execute(
                "SELECT run_key, status, termination, best_fitness, "
                "best_generation, best_index, generations, result FROM runs "
                "ORDER BY ordinal"
            ).fetchall(),
            "generations": db.execute(
                "SELECT run_key, generation, best, mean, median, worst, "
                "diversity, requested, simulated, invalid, rng_state "
                "FROM generations ORDER BY run_key, generation"
            ).fetchall(),
            "individuals": db.execute(
                "SELECT * FROM individuals ORDER BY run_key, generation, idx"
            ).fetchall(),
        }
    finally:
        db.close()


@pytest.fixture(scope="session")
def smoke_evolve(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("evolve") / "smoke"
    result = invoke("evolve", "--config", SMOKE, "--out", out, "--workers", "2", "--quiet")
    assert result.exit_code == 0, result.output
    return out
