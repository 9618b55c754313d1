"""benchmarks/contrasts.py on a real smoke contrast (no seed champions) beside a smoke
sweep of the paper's protocol: the tests pair run by run, the diagnostics are read
from the summaries, and only the contrasts' tests are Holm-corrected."""

from __future__ import annotations

import json
import sys

import yaml
from benchmark_helpers import load_benchmark
from evolution_helpers import SMOKE, invoke


def test_a_contrast_is_reported_beside_the_paper_protocol(
    smoke_evolve, smoke_adapt, tmp_path, monkeypatch
):
    config = yaml.safe_load(SMOKE.read_text())
    config["name"] = "no-champions"
    config["adaptation"]["place_champions"] = False
    path = tmp_path / "contrast.yaml"
    path.write_text(yaml.safe_dump(config))
    out = tmp_path / "contrast"
    result = invoke(
        "adapt", "--from", smoke_evolve, "--config", path, "--out", out, "--workers", "2", "--quiet"
    )
    assert result.exit_code == 0, result.output
    contrasts = load_benchmark("contrasts")
    monkeypatch.setattr(contrasts, "LEVELS", (2,))  # the smoke config's level and runs
    monkeypatch.setattr(contrasts, "RUNS", 2)
    summary = json.loads((out / "summary.json").read_text())
    lv = contrasts.level_result(summary, 2)
    # without champions, generation 0's best was drawn from the grammar in every run
    for arm in ("G", "G*"):
        assert lv["arms"][arm]["mechanism"]["generation0_best_made_by"] == {"init": 2}
        assert lv["arms"][arm]["mechanism"]["ancestry_share_from_grammar"] == 1.0
    (level,) = summary["levels"]
    test = lv["G* - G, final"]
    assert test["pairs"] == 2
    assert (
        test["mean_difference"]
        == sum(
            b - a
            for a, b in zip(level["arms"]["G"]["final"], level["arms"]["G*"]["final"], strict=True)
        )
        / 2
    )

    report = tmp_path / "contrasts.json"
    argv = [
        "contrasts.py",
        str(out / "summary.json"),
        "--decisive",
        str(smoke_adapt / "summary.json"),
        "--json",
        str(report),
    ]
    monkeypatch.setattr(sys, "argv", argv)
    contrasts.main()
    results = json.loads(report.read_text())["results"]
    assert set(results) == {contrasts.PAPER, "no-champions"}
    paper = results[contrasts.PAPER]["2"]
    decisive = json.loads((smoke_adapt / "summary.json").read_text())
    # what the script writes is what the level's statistics are, for both protocols
    assert paper == json.loads(json.dumps(contrasts.level_result(decisive, 2)))
    assert results["no-champions"]["2"] == json.loads(json.dumps(lv))
    seen = decisive["mechanism"]["2"]["G"]
    assert (
        paper["arms"]["G"]["mechanism"]["generation0_best_made_by"]
        == (seen["generation0"]["best_made_by"])
    )
