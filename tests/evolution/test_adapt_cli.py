"""`snakegp adapt` end to end on experiments/smoke.yaml, from a smoke evolve experiment."""

from __future__ import annotations

import json
import sqlite3

import numpy as np
from evolution_helpers import SMOKE, invoke

from snakebot.config import ExperimentConfig, PhysicsConfig, load_config
from snakebot.experiments.adapt import evenly_damaged, level_damage, started_damage
from snakebot.gp import Genotype, angle_tables, load_genotype
from snakebot.physics import record


def test_even_damage_rule():
    physics = PhysicsConfig()
    assert evenly_damaged(0, physics) == ()  # the control
    assert evenly_damaged(1, physics) == (7,)
    assert evenly_damaged(2, physics) == (3, 10)
    assert evenly_damaged(4, physics) == (1, 5, 8, 12)
    assert evenly_damaged(8, physics) == (0, 2, 4, 6, 7, 9, 11, 13)
    for n in range(1, 15):
        chosen = evenly_damaged(n, physics)
        assert len(set(chosen)) == n and all(0 <= s <= 13 for s in chosen)


def test_level_damage_spreads_every_level_evenly():
    config = load_config(ExperimentConfig, None, {"adaptation": {"damage_levels": [1, 2, 4, 8]}})
    assert level_damage(config) == {
        1: (7,),
        2: (3, 10),
        4: (1, 5, 8, 12),
        8: (0, 2, 4, 6, 7, 9, 11, 13),
    }


def test_damage_level_0_is_the_healthy_body_evolved_on(smoke_evolve, smoke_adapt, tmp_path):
    # The control: generation 0 holds the champions on the body they were evolved on,
    # so its best is Fh itself, bit for bit (Fh is the best champion re-measured the
    # same way), unless a program drawn from the grammar beats them all. smoke_adapt
    # has learned G* from smoke_evolve.
    out = tmp_path / "control"
    result = invoke(
        "adapt",
        "--from",
        smoke_evolve,
        "--config",
        SMOKE,
        "--damaged",
        "0,2",
        "--out",
        out,
        "--workers",
        "2",
        "--quiet",
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    control, damaged = summary["levels"]
    assert control["damage"] == 0 and control["segments"] == []
    assert control["sentence"].startswith("No segment damaged (the control)")
    assert damaged["damage"] == 2 and damaged["segments"] == [3, 10]
    db = sqlite3.connect(out / "store.sqlite")
    try:
        first = db.execute(
            "SELECT g.run_key, g.best, (SELECT i.origin FROM individuals i WHERE "
            "i.run_key = g.run_key AND i.generation = 0 AND i.fitness = g.best ORDER BY i.idx "
            "LIMIT 1) FROM generations g WHERE g.generation = 0 ORDER BY g.run_key"
        ).fetchall()
    finally:
        db.close()
    control_runs = [(key, best, origin) for key, best, origin in first if key.startswith("d0-")]
    assert {key for key, _, _ in control_runs} == {
        f"d0-{arm}-run-0{k}" for arm in ("G", "Gstar") for k in range(2)
    }
    assert any(origin == "champion" for _, _, origin in control_runs)
    for _, best, origin in control_runs:
        assert best == summary["fh"] if origin == "champion" else best > summary["fh"]
    assert all(best != summary["fh"] for key, best, _ in first if key.startswith("d2-"))


def test_adapt_damages_the_levels_of_its_config(smoke_adapt):
    """The segments `adapt` damaged (its store) are level_damage's, as `reproduce`'s are."""
    config = load_config(ExperimentConfig, smoke_adapt / "config.yaml")
    assert started_damage(smoke_adapt) == level_damage(config) == {2: (3, 10)}


def test_outputs(smoke_adapt):
    out = smoke_adapt
    for name in [
        "summary.json",
        "recovery.csv",
        "recovery.md",
        "figures/adaptation.png",
        "figures/adaptation.svg",
        "grammar.json",
        "manifest.json",
        "config.yaml",
    ]:
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    (level,) = summary["levels"]
    assert level["damage"] == 2 and level["segments"] == [3, 10]
    assert set(level["arms"]) == {"G", "G*"}
    assert 0 <= level["p_final"] <= 1 and 0 <= level["a12_final"] <= 1
    assert summary["fh"] > 0 and summary["purpose"] == "test"
    for arm in level["arms"].values():
        assert arm["runs"] == 2 and len(arm["final"]) == 2
        low, high = arm["final_ci95"]
        assert low <= arm["final_mean"] <= high and low >= 0
        assert len(arm["curve_mean"]) == level["last_generation"] + 1
        assert all(
            lo <= m <= hi
            for lo, m, hi in zip(
                arm["curve_low"], arm["curve_mean"], arm["curve_high"], strict=True
            )
        )
    assert level["sentence"].startswith("2 segments damaged: G* recovered to")
    markdown = (out / "recovery.md").read_text()
    assert "94%" in markdown or "0.94" in markdown


def rows(directory, query, *args):
    db = sqlite3.connect(directory / "store.sqlite")
    try:
        return db.execute(query, args).fetchall()
    finally:
        db.close()


def test_initial_population_holds_healthy_bests_unchanged(smoke_evolve, smoke_adapt):
    healthy = json.loads((smoke_evolve / "summary.json").read_text())
    bests = [load_genotype(smoke_evolve / r["best_xml"]) for r in healthy["runs"]]
    for key in ["d2-G-run-00", "d2-Gstar-run-01"]:
        gen0 = rows(
            smoke_adapt,
            "SELECT idx, origin, genotype_xml FROM individuals WHERE "
            "run_key = ? AND generation = 0 ORDER BY idx",
            key,
        )
        seeded = [Genotype.from_xml(xml) for idx, origin, xml in gen0 if origin == "champion"]
        assert seeded == bests
        assert [origin for _, origin, _ in gen0[: len(bests)]] == ["champion"] * len(bests)


def test_both_arms_see_the_same_seeds(smoke_adapt):
    specs = dict(rows(smoke_adapt, "SELECT run_key, spec FROM runs"))
    for k in range(2):
        g = json.loads(specs[f"d2-G-run-{k:02d}"])
        gstar = json.loads(specs[f"d2-Gstar-run-{k:02d}"])
        assert g["spawn_key"] == gstar["spawn_key"] and g["seed"] == gstar["seed"]
        assert g["arm"] == "G" and gstar["arm"] == "G*"
        states = [
            rows(
                smoke_adapt,
                "SELECT rng_state FROM generations WHERE run_key = ? ORDER BY generation",
                key,
            )
            for key in (f"d2-G-run-{k:02d}", f"d2-Gstar-run-{k:02d}")
        ]
        assert states[0] == states[1]
    assert (
        json.loads(specs["d2-G-run-00"])["spawn_key"]
        != json.loads(specs["d2-G-run-01"])["spawn_key"]
    )


def test_damaged_joints_never_move_under_their_own_actuators(smoke_adapt):
    config = load_config(ExperimentConfig, smoke_adapt / "config.yaml")
    physics = config.physics
    genotype = load_genotype(smoke_adapt / "best" / "d2-Gstar-run-00.xml")
    pitch, yaw = angle_tables(genotype, physics)
    # Keep only the commands to the damaged joints: the body must not move at all.
    keep = np.zeros(physics.joints, bool)
    keep[[3, 10]] = True
    pitch = np.ascontiguousarray(np.where(keep, pitch, 0.0))
    yaw = np.ascontiguousarray(np.where(keep, yaw, 0.0))
    rec = record(pitch, yaw, physics, damaged=(3, 10))
    assert np.max(np.abs(rec.joint_angles[:, [3, 10], :])) < 0.02
    assert rec.result.displacement_m < 0.01
    recording = np.load(smoke_adapt / "best" / "d2-Gstar-run-00.npz")
    assert list(recording["damaged"]) == [3, 10]


def test_report_on_adapt_directory(smoke_adapt):
    before = json.loads((smoke_adapt / "summary.json").read_text())
    result = invoke("report", smoke_adapt)
    assert result.exit_code == 0, result.output
    assert json.loads((smoke_adapt / "summary.json").read_text()) == before


def test_bad_input(smoke_evolve, tmp_path):
    cases = [
        (["--damaged", "15"], "adaptation.damage_levels"),
        (["--damaged", "2,x"], "integer"),
        (["--damaged", "1,2", "--segments", "3,7"], "--segments"),
        (["--segments", "3,14"], "out of range"),
    ]
    for extra, message in cases:
        result = invoke(
            "adapt",
            "--from",
            smoke_evolve,
            "--config",
            SMOKE,
            "--out",
            tmp_path / "x",
            "--quiet",
            *extra,
        )
        assert result.exit_code == 2, extra
        assert message in result.output, (extra, result.output)
        assert not (tmp_path / "x").exists()
    result = invoke(
        "adapt",
        "--from",
        tmp_path / "nothing",
        "--config",
        SMOKE,
        "--out",
        tmp_path / "y",
        "--quiet",
    )
    assert result.exit_code == 2 and "no such healthy experiment" in result.output
    assert not (tmp_path / "y").exists()


def test_first_run_makes_the_later_runs_of_a_sweep_alone(smoke_evolve, smoke_adapt, tmp_path):
    """adaptation.first_run 1 with one run per arm is run 1 of the two-run sweep, bit
    for bit: fresh runs (a confirmation's) share no seed with runs 0..first_run-1."""
    out = tmp_path / "later"
    later = ["--set", "adaptation.runs=1", "--set", "adaptation.first_run=1"]
    result = invoke("adapt", "--from", smoke_evolve, "--config", SMOKE, "--out", out, *later)
    assert result.exit_code == 0, result.output
    keys = [k for (k,) in rows(out, "SELECT run_key FROM runs ORDER BY ordinal")]
    assert keys == ["d2-G-run-01", "d2-Gstar-run-01"]
    query = (
        "SELECT generation, idx, genotype_xml, fitness FROM individuals "
        "WHERE run_key = ? ORDER BY generation, idx"
    )
    for key in keys:
        assert rows(out, query, key) == rows(smoke_adapt, query, key)


def test_a_partial_config_of_another_version_is_refused_naming_its_version(smoke_evolve, tmp_path):
    """An old config_version in a partial --config would bring that version's physics
    along; the refusal names the key the user gave, not the physics it implied."""
    partial = tmp_path / "partial.yaml"
    partial.write_text("config_version: 1\nadaptation:\n  runs: 1\n")
    result = invoke("adapt", "--from", smoke_evolve, "--config", partial, "--out", tmp_path / "x")
    assert result.exit_code == 2
    assert "config_version 1" in result.output and "physics" not in result.output
    assert not (tmp_path / "x").exists()


def test_a_sweep_of_g_alone_needs_no_learned_grammar(tmp_path):
    healthy = tmp_path / "healthy"
    made = invoke("evolve", "--config", SMOKE, "--out", healthy, "--quiet", "--set", "runs=1")
    assert made.exit_code == 0 and not (healthy / "grammar.json").exists()
    g_only = invoke(
        "adapt",
        "--from",
        healthy,
        "--config",
        SMOKE,
        "--grammars",
        "G",
        "--out",
        tmp_path / "g",
        "--quiet",
    )
    assert g_only.exit_code == 0, g_only.output
    keys = [k for (k,) in rows(tmp_path / "g", "SELECT run_key FROM runs ORDER BY ordinal")]
    assert keys and all("-G-" in k for k in keys)
    with_gstar = invoke("adapt", "--from", healthy, "--config", SMOKE, "--out", tmp_path / "b")
    assert with_gstar.exit_code == 2 and "no learned grammar" in with_gstar.output
    assert not (tmp_path / "b").exists()
