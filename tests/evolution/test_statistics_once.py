"""The statistics of a sweep (2,000-resample bootstraps per arm and level) are made once per
command: `adapt` and `report --html` compute them once and pass them to every file and
table that shows them."""

from __future__ import annotations

import json
import shutil

import pytest
from evolution_helpers import invoke

import snakebot.report.adapt as report_adapt


@pytest.fixture
def level_passes(monkeypatch) -> list[int]:
    """The damage level of every call of ``level_stats``: a pass of sweep_stats calls
    it once per damage level."""
    calls: list[int] = []
    real = report_adapt.level_stats

    def counted(damage, *args, **kwargs):
        calls.append(damage)
        return real(damage, *args, **kwargs)

    monkeypatch.setattr(report_adapt, "level_stats", counted)
    return calls


def _levels(directory) -> list[int]:
    return [
        level["damage"] for level in json.loads((directory / "summary.json").read_text())["levels"]
    ]


def test_adapt_makes_the_statistics_once(smoke_evolve, smoke_adapt, tmp_path, level_passes):
    copy = tmp_path / "adapt"
    shutil.copytree(smoke_adapt, copy)
    result = invoke("adapt", "--from", smoke_evolve, "--out", copy, "--resume", "--quiet")
    assert result.exit_code == 0, result.output
    assert level_passes == _levels(copy) != []


def test_report_html_makes_the_statistics_once(smoke_adapt, tmp_path, level_passes):
    copy = tmp_path / "adapt"
    shutil.copytree(smoke_adapt, copy)
    result = invoke("report", copy, "--html", "--no-animations")
    assert result.exit_code == 0, result.output
    assert level_passes == _levels(copy) != []
