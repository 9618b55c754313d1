"""The rolling-resistance models, evaluation noise and multi-fidelity evaluation."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from snakegp.main import main
from store_helpers import committed_generations, kill_after, store_rows

from snakebot.config import ExperimentConfig, PhysicsConfig, load_config
from snakebot.fidelity import (
    Fidelity,
    full_fidelity,
    measure,
    reference_fidelity,
    screen_fidelity,
)
from snakebot.gp import Genotype, angle_tables
from snakebot.physics import REFERENCE_SERPENOID, record, serpenoid_tables, simulate

REPO = Path(__file__).resolve().parents[1]
TORQUE = PhysicsConfig(rolling_model="torque")
#: The reference serpenoid under the first default physics (rows, dWorldStep, 5 ms),
#: as the first solver study recorded it: the old model must keep giving it.
ROWS_REFERENCE_FITNESS = 127.16053943506829


def test_the_old_model_gives_its_recorded_reference_fitness():
    rows = PhysicsConfig(
        rolling_model="rows", solver="step", substeps=10, friction_directions="axes"
    )
    assert simulate(*serpenoid_tables(*REFERENCE_SERPENOID, rows), rows).fitness == (
        ROWS_REFERENCE_FITNESS
    )


#: How far a body at rest may creep in 3 s: nothing under dWorldStep; QuickStep's
#: iterative solution leaves a residual of about a micrometre (measured 0.9-1.1 um).
REST_CREEP_M = {"step": 1e-9, "quickstep": 5e-6}


@pytest.mark.parametrize("solver", ["step", "quickstep"])
@pytest.mark.parametrize("model", ["torque", "rows", "none"])
def test_a_body_at_rest_stays_at_rest(model, solver):
    physics = PhysicsConfig(rolling_model=model, solver=solver, control_steps=60)
    zeros = np.zeros((physics.control_steps, physics.joints))
    rec = record(zeros, zeros, physics)
    assert rec.result.valid and rec.result.displacement_m < REST_CREEP_M[solver]
    moved = rec.trajectory[-1] - rec.trajectory[0]
    assert np.abs(moved[:, :2]).max() < 10 * REST_CREEP_M[solver]  # no sliding, no rolling
    assert np.abs(moved[:, 2]).max() < 1e-5  # soft contacts settle a few micrometres


def _coast(model: str) -> float:
    """Drive a wave for 3 s, then hold still for 6 s: how far the body moves in the last 3 s."""
    physics = dataclasses.replace(PhysicsConfig(), rolling_model=model)
    pitch, yaw = serpenoid_tables(0.6, 0.0, 0.6, 0.5, 0.0, physics)
    pitch[60:], yaw[60:] = 0.0, 0.0
    rec = record(np.ascontiguousarray(pitch), np.ascontiguousarray(yaw), physics)
    com = rec.trajectory[:, :, :2].mean(axis=1)
    return float(np.linalg.norm(com[-1] - com[120]))


def test_spinning_spheres_slow_and_stop_under_rolling_resistance():
    assert _coast("torque") < 1e-3  # stopped well before the end
    assert _coast("none") > 10 * _coast("torque")  # free spheres roll on


def test_damaged_joints_are_limp_under_the_torque_model():
    pitch, yaw = serpenoid_tables(*REFERENCE_SERPENOID, TORQUE)
    keep = np.zeros(TORQUE.joints, bool)
    keep[[3, 10]] = True
    only_damaged = [np.ascontiguousarray(np.where(keep, t, 0.0)) for t in (pitch, yaw)]
    rec = record(*only_damaged, TORQUE, damaged=(3, 10))
    assert np.max(np.abs(rec.joint_angles[:, [3, 10], :])) < 0.02
    assert rec.result.displacement_m < 0.01


def test_torque_reruns_are_bit_identical_in_one_and_two_processes():
    tables = serpenoid_tables(*REFERENCE_SERPENOID, TORQUE)
    here = [simulate(*tables, TORQUE).fitness for _ in range(2)]
    code = (
        "from snakebot.config import PhysicsConfig\n"
        "from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables, simulate\n"
        "p = PhysicsConfig(rolling_model='torque')\n"
        "print(repr(simulate(*serpenoid_tables(*REFERENCE_SERPENOID, p), p).fitness))\n"
    )
    there = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert here[0] == here[1] == float(there)


def test_perturbed_trials_turn_the_body_and_aggregate():
    tables = serpenoid_tables(*REFERENCE_SERPENOID, TORQUE)
    fidelity = Fidelity("full", TORQUE, (0.0, 45.0), "mean")
    (mean,) = measure(fidelity, tables[0][None], tables[1][None], ())
    singles = [
        measure(
            dataclasses.replace(fidelity, headings_deg=(h,)), tables[0][None], tables[1][None], ()
        )[0]
        for h in (0.0, 45.0)
    ]
    assert mean.fitness == math.fsum(s.fitness for s in singles) / 2
    assert singles[0].fitness != singles[1].fitness  # the turn is felt (numerics, friction)
    assert abs(singles[0].fitness - singles[1].fitness) < 0.1 * singles[0].fitness
    (low,) = measure(
        dataclasses.replace(fidelity, aggregate="min"), tables[0][None], tables[1][None], ()
    )
    assert low.fitness == min(s.fitness for s in singles)


def _multi_fidelity_config(tmp_path, generations: int = 3):
    smoke = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())
    smoke["fidelity"] = {
        "trials": 2,
        "heading_step_deg": 45.0,
        "screen_substeps": 2,
        "screen_rolling_model": "torque",
        "racing": False,
    }
    smoke["evolution"].update(
        max_generations=generations, stagnation_generations=generations, target_fitness=1e9
    )
    path = tmp_path / "multi.yaml"
    path.write_text(yaml.safe_dump(smoke))
    return path


def test_multi_fidelity_keeps_the_confirmed_fitness_in_store_and_cache(tmp_path):
    config_path = _multi_fidelity_config(tmp_path)
    out = tmp_path / "mf"
    result = CliRunner().invoke(
        main,
        ["evolve", "--config", str(config_path), "--out", str(out), "--workers", "1", "--quiet"],
    )
    assert result.exit_code == 0, result.output
    config = load_config(ExperimentConfig, out / "config.yaml")
    full, screen = full_fidelity(config), screen_fidelity(config)
    assert screen is not None and full.trials == 2
    rows = store_rows(out)
    trials = {(t[0], t[1], t[2]): t[4] for t in rows["trials"]}  # (run, fidelity, hash): fitness
    summary = json.loads((out / "summary.json").read_text())
    for run in summary["runs"]:
        genotype = Genotype.from_xml((out / run["best_xml"]).read_text())
        pitch, yaw = angle_tables(genotype, config.physics)
        (confirmed,) = measure(full, pitch[None], yaw[None], ())
        assert run["best_fitness"] == confirmed.fitness  # the champion's fitness is full
    db_individuals = rows["individuals"]
    names = [
        "run_key",
        "generation",
        "idx",
        "origin",
        "genotype_xml",
        "tables_hash",
        "fitness",
        "valid",
        "reason",
        "direction_deg",
        "displacement_m",
        "fidelity",
    ]
    by_generation: dict[tuple[str, int], list[dict]] = {}
    for row in db_individuals:
        rec = dict(zip(names, row[: len(names)], strict=True))
        by_generation.setdefault((rec["run_key"], rec["generation"]), []).append(rec)
    for (run_key, _gen), individuals in by_generation.items():
        ranked = sorted(individuals, key=lambda r: (-r["fitness"], r["idx"]))
        top = ranked[: max(config.evolution.elitism, 1)]
        assert all(r["fidelity"] == "full" for r in top)  # elites and best are confirmed
        for r in individuals:  # each fitness is its cache entry at its fidelity
            assert trials[(run_key, r["fidelity"], r["tables_hash"])] == r["fitness"]


def test_multi_fidelity_resumes_with_its_caches(tmp_path):
    """Killed mid-run and resumed: the same store as an uninterrupted run (counts of
    simulated trials included, so both caches were rebuilt exactly)."""
    config_path = _multi_fidelity_config(tmp_path, generations=8)
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    args = ["evolve", "--config", str(config_path), "--workers", "1", "--quiet"]
    assert CliRunner().invoke(main, [*args, "--out", str(reference)]).exit_code == 0
    kill_after(args, killed, 3, timeout_s=120)
    assert 3 <= committed_generations(killed) < committed_generations(reference)
    again = CliRunner().invoke(main, ["evolve", "--out", str(killed), "--resume", "--quiet"])
    assert again.exit_code == 0, again.output
    assert store_rows(killed) == store_rows(reference)


@pytest.mark.parametrize("directions", ["axes", "slip"])
def test_a_body_at_rest_stays_at_rest_whatever_the_friction_directions(directions):
    physics = PhysicsConfig(friction_directions=directions, solver="step", control_steps=60)
    zeros = np.zeros((physics.control_steps, physics.joints))
    rec = record(zeros, zeros, physics)
    assert rec.result.valid and rec.result.displacement_m < REST_CREEP_M["step"]


def test_slip_aligned_friction_is_another_model_and_less_anisotropic():
    """Friction along the slip does not prefer the contact frame's axes: the reference
    gait turned to four headings spreads less than under the axis-aligned pyramid
    (measured: std/mean 0.008 with the axes, 0.004 along the slip)."""
    spreads, means = {}, {}
    for directions in ("axes", "slip"):
        physics = PhysicsConfig(friction_directions=directions, solver="step")
        tables = serpenoid_tables(*REFERENCE_SERPENOID, physics)
        f = [
            measure(Fidelity("x", physics, (h,)), tables[0][None], tables[1][None], ())[0].fitness
            for h in (0.0, 22.5, 45.0, 67.5)
        ]
        spreads[directions], means[directions] = np.std(f) / np.mean(f), np.mean(f)
    assert spreads["slip"] < spreads["axes"]
    assert means["slip"] != means["axes"]  # it is a different model, and it is used


#: The cache salts of config_version 2's experiments, as that version wrote them
#: (sha256 prefixes of Fidelity.cache_salt((3, 7))): a version-2 experiment resumes
#: with its cache keys whatever fields were added since.
VERSION_2_SALTS = {
    ("paper", "full"): "3d86cca79abb9da6",
    ("paper", "screen"): "99e93d9ae98f55c9",
    ("paper", "reference"): "b68ccb953d766600",
    ("smoke", "full"): "ef8c93654e10299d",
    ("smoke", "screen"): "44232786b5f4095b",
}


@pytest.mark.parametrize(("name", "level"), list(VERSION_2_SALTS))
def test_version_2_experiments_keep_their_cache_keys(tmp_path, name, level):
    data = yaml.safe_load((REPO / "experiments" / f"{name}.yaml").read_text())
    data["config_version"] = 2
    path = tmp_path / "v2.yaml"
    path.write_text(yaml.safe_dump(data))
    config = load_config(ExperimentConfig, path)
    fidelity = {
        "full": full_fidelity(config),
        "screen": screen_fidelity(config),
        "reference": reference_fidelity(config.physics),
    }[level]
    assert fidelity is not None
    salt = hashlib.sha256(fidelity.cache_salt((3, 7))).hexdigest()[:16]
    assert salt == VERSION_2_SALTS[name, level]


def test_an_artefact_keeps_less_than_the_one_threshold_of_its_recorded_fitness():
    from snakebot.fidelity import ARTEFACT_KEEP, is_artefact, is_artefact_of, kept_share

    assert ARTEFACT_KEEP == 0.8
    assert kept_share(60.0, 100.0) == 0.6 and kept_share(5.0, 0.0) is None
    assert is_artefact_of(79.9, 100.0) and not is_artefact_of(80.0, 100.0)
    assert not is_artefact_of(120.0, 100.0)  # a gait that does better elsewhere is real
    assert not is_artefact_of(-5.0, 0.0)  # nothing recorded: nothing to lose
    assert is_artefact(0.5) and not is_artefact(None)
