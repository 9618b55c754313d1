"""Smoke-sized experiments with their reports, made once per session (experiments/smoke.yaml)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from headless import SMOKE, invoke


@pytest.fixture(scope="session")
def evolve_report(tmp_path_factory) -> dict:
    """An evolve experiment after `report --html` (animations and gait analysis on)."""
    out = tmp_path_factory.mktemp("report-evolve") / "smoke"
    made = invoke("evolve", "--config", SMOKE, "--out", out, "--workers", "2", "--quiet")
    assert made.exit_code == 0, made.output
    summary_before = json.loads((out / "summary.json").read_text())
    result = invoke("report", out, "--html")
    assert result.exit_code == 0, result.output
    return {"dir": out, "output": result.output, "summary_before": summary_before}


@pytest.fixture(scope="session")
def adapt_report(evolve_report, tmp_path_factory) -> dict:
    """An adapt experiment from that evolve one after `report --html --no-animations`."""
    healthy: Path = evolve_report["dir"]
    learned = invoke("learn-grammar", "--from", healthy, "--quiet")
    assert learned.exit_code == 0, learned.output
    out = tmp_path_factory.mktemp("report-adapt") / "smoke"
    made = invoke(
        "adapt", "--from", healthy, "--config", SMOKE, "--out", out, "--workers", "2", "--quiet"
    )
    assert made.exit_code == 0, made.output
    result = invoke("report", out, "--html", "--no-animations")
    assert result.exit_code == 0, result.output
    return {"dir": out, "output": result.output}


@pytest.fixture(params=["evolve", "adapt"])
def experiment(request, evolve_report, adapt_report, tmp_path):
    """A copy of the smoke evolve or adapt experiment, for tests that change it."""
    source = evolve_report["dir"] if request.param == "evolve" else adapt_report["dir"]
    copy = tmp_path / request.param
    shutil.copytree(source, copy)
    return copy
