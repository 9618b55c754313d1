"""`snakegp bench` end to end on smoke-sized trials (the figures themselves are not timed)."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner
from snakegp.main import main

from snakebot.bench import benchmark_population
from snakebot.config import TreeLimits

SMOKE = Path(__file__).resolve().parents[2] / "experiments" / "smoke.yaml"


def invoke(*args: object):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_benchmark_population_is_fixed():
    first = [g.key() for g in benchmark_population(6, TreeLimits())]
    again = [g.key() for g in benchmark_population(6, TreeLimits())]
    other = [g.key() for g in benchmark_population(6, TreeLimits(), seed=1)]
    assert first == again and first != other and len(set(first)) == 6


def test_bench_json(tmp_path):
    out = tmp_path / "bench.json"
    result = invoke(
        "bench",
        "--config",
        SMOKE,
        "--programs",
        6,
        "--workers",
        "2",
        "--dask",
        "local",
        "--evolve-population",
        6,
        "--evolve-generations",
        1,
        "--repeat",
        2,
        "--json",
        "--out",
        out,
    )
    assert result.exit_code == 0, result.output
    results = json.loads(result.output)
    assert results["repeat"] == 2
    assert json.loads(out.read_text()) == results
    timings = {(t["backend"], t["workers"]): t for t in results["timings"]}
    assert set(timings) == {("local", 1), ("local", 2), ("dask", 2)}  # 1 is always timed
    for timing in timings.values():
        assert 1 <= timing["trials"] <= 7  # identical tables are simulated once
        assert timing["tasks"] >= 1
        assert 0 < timing["physics_s"] <= timing["workers"] * timing["wall_s"]
        assert 0 <= timing["outside_physics_share"] < 1
        assert timing["us_per_physics_step"] > 0
        # 60 control steps of 5 physics steps each per trial
        assert timing["physics_steps"] == timing["trials"] * 60 * 5
    # every backend simulated the same population
    assert len({t["trials"] for t in timings.values()}) == 1
    assert results["outside_physics_share"] == timings[("local", 1)]["outside_physics_share"]
    speedups = {(s["backend"], s["workers"]): s["speedup"] for s in results["scaling"]}
    assert speedups[("local", 1)] == 1.0
    cache = results["cache"]
    assert 0 < cache["simulated"] <= cache["requested"]
    assert cache["hit_rate"] == 1 - cache["simulated"] / cache["requested"]


def test_bench_table_and_bad_input(tmp_path):
    result = invoke(
        "bench",
        "--config",
        SMOKE,
        "--programs",
        2,
        "--workers",
        "1",
        "--dask",
        "none",
        "--evolve-population",
        0,
    )
    assert result.exit_code == 0, result.output
    assert result.stdout.strip()  # the table is printed; its numbers are --json's data
    for args, word in [
        (["--programs", "0"], "--programs"),
        (["--workers", "0"], "--workers"),
        (["--workers", "x"], "--workers"),
    ]:
        bad = invoke("bench", "--config", SMOKE, *args)
        assert bad.exit_code == 2 and word in bad.output and "Traceback" not in bad.output
