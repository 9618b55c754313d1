"""benchmarks/online_rates.py on a real smoke sweep: a G*+ arm alone pairs run by run
with a G and G* sweep of the same healthy experiment, and its tests and drift are read
from the summaries as the script reports them."""

from __future__ import annotations

import json
import sys

from benchmark_helpers import load_benchmark
from evolution_helpers import SMOKE, invoke


def test_a_g_star_plus_sweep_pairs_with_the_decisive_runs(
    smoke_evolve, smoke_adapt, tmp_path, monkeypatch
):
    out = tmp_path / "online"
    result = invoke(
        "adapt",
        "--from",
        smoke_evolve,
        "--config",
        SMOKE,
        "--arms",
        "G*+",
        "--set",
        "adaptation.online_rate=0.3",
        "--out",
        out,
        "--workers",
        "2",
        "--quiet",
    )
    assert result.exit_code == 0, result.output
    rates = load_benchmark("online_rates")
    monkeypatch.setattr(rates, "LEVELS", (2,))  # the smoke config's one level and 2 runs
    monkeypatch.setattr(rates, "RUNS", 2)
    decisive = json.loads((smoke_adapt / "summary.json").read_text())
    plus = json.loads((out / "summary.json").read_text())
    # the premise of the pairing: run k of G*+ starts where run k of G* does (same seed,
    # same table at generation 0)
    (plus_level,) = plus["levels"]
    (level,) = decisive["levels"]
    assert plus_level["arms"]["G*+"]["curve_mean"][0] == level["arms"]["G*"]["curve_mean"][0]

    got = rates.sweep_result(out / "summary.json", decisive)
    assert (got["online_rate"], got["online_programs"]) == (0.3, 1)
    lv = got["levels"]["2"]
    assert len(lv["drift"]["mean_tv"]) == 3  # generations 0, 1, 2
    assert all(m <= x for m, x in zip(lv["drift"]["mean_tv"], lv["drift"]["max_tv"], strict=True))
    assert lv["drift"]["max_tv"][-1] > 0  # at rate 0.3 the table moved
    test = lv["G*+ - G*, final"]
    assert test["pairs"] == 2 and (test["a"], test["b"]) == ("G*+", "G*")
    assert test["mean_a"] == sum(plus_level["arms"]["G*+"]["final"]) / 2

    path = tmp_path / "rates.json"
    argv = [
        "online_rates.py",
        str(out / "summary.json"),
        "--decisive",
        str(smoke_adapt / "summary.json"),
        "--json",
        str(path),
    ]
    monkeypatch.setattr(sys, "argv", argv)
    rates.main()
    (sweep,) = json.loads(path.read_text())["sweeps"]
    tests = [t for key, t in sweep["levels"]["2"].items() if key.startswith("G*+ - ")]
    assert sorted((t["b"], t["pairs"]) for t in tests) == [("G", 2), ("G", 2), ("G*", 2), ("G*", 2)]
    assert sweep == json.loads(json.dumps(got))  # the file holds what the sweep's tests are
