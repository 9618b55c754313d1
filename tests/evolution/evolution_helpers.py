"""Helpers of the evolution tests (a module of its own: `conftest` names are not unique)."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner
from snakegp.main import main
from store_helpers import store_rows  # noqa: F401 (re-exported for the tests here)

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "experiments" / "smoke.yaml"


def invoke(*args: str):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
