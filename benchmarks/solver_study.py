"""The solver study of docs/physics.md: fitness error and cost per trial of
solver x step size x iterations against a reference (dWorldStep, dt = 2.5 ms).

    python benchmarks/solver_study.py --out benchmarks/results/solver_study.json
    python benchmarks/solver_study.py --programs 50   # add random GP programs from G

Selection rule (of the first solver study): the default was the setting with the lowest mean cost
whose mean absolute fitness error is at most 5% of the mean reference fitness.
Trials run two at a time in separate processes (one trial per process at a
time, as everywhere in snakegp); cost is wall time of the trial in its worker.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from snakebot.config import PhysicsConfig
from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables, simulate

REFERENCE = {"solver": "step", "substeps": 20, "iterations": 20}
CANDIDATES = [
    {"solver": "step", "substeps": s, "iterations": 20} for s in (1, 2, 4, 5, 6, 8, 10)
] + [
    {"solver": "quickstep", "substeps": s, "iterations": it}
    for s in (2, 5, 10)
    for it in (10, 20, 50, 100)
]
TOLERANCE = 0.05


def benchmark_gaits(n_random: int, n_programs: int, seed: int) -> list[dict]:
    """Named gaits as (pitch, yaw) tables on the default body."""
    physics = PhysicsConfig()
    gaits = [
        {"name": "reference serpenoid", "tables": serpenoid_tables(*REFERENCE_SERPENOID, physics)},
        {
            "name": "flat lateral wave",
            "tables": serpenoid_tables(0.5, 0.0, 0.31416, 0.7, 0.0, physics),
        },
    ]
    rng = np.random.default_rng(seed)
    for k in range(n_random):
        params = (
            rng.uniform(0.1, 0.8),
            rng.uniform(0.0, 0.5),
            rng.uniform(0.1, 0.8),
            rng.uniform(0.2, 1.5),
            rng.uniform(0.0, 2 * np.pi),
        )
        gaits.append(
            {"name": f"random serpenoid {k}", "tables": serpenoid_tables(*params, physics)}
        )
    if n_programs:
        from snakebot.config import TreeLimits
        from snakebot.gp import angle_tables, ramped_population
        from snakebot.grammar import context_free_grammar

        programs = ramped_population(
            context_free_grammar(), np.random.default_rng(seed), n_programs, TreeLimits()
        )
        for k, genotype in enumerate(programs):
            tables = angle_tables(genotype, physics)
            gaits.append({"name": f"random program {k}", "tables": tables})
    return gaits


def run_one(args: tuple[np.ndarray, np.ndarray, dict]) -> tuple[float, float, bool]:
    pitch, yaw, setting = args
    physics = dataclasses.replace(PhysicsConfig(), **setting)
    start = time.perf_counter()
    result = simulate(pitch, yaw, physics)
    return result.fitness, time.perf_counter() - start, result.valid


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random", type=int, default=10, help="random serpenoid gaits")
    parser.add_argument("--programs", type=int, default=0, help="random GP programs from G")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/solver_study.json"))
    args = parser.parse_args()

    gaits = benchmark_gaits(args.random, args.programs, args.seed)
    settings = [REFERENCE, *CANDIDATES]
    jobs = [(g["tables"][0], g["tables"][1], s) for s in settings for g in gaits]
    with ProcessPoolExecutor(args.workers) as pool:
        outcomes = list(pool.map(run_one, jobs, chunksize=1))

    n = len(gaits)
    table = []
    for i, setting in enumerate(settings):
        rows = outcomes[i * n : (i + 1) * n]
        table.append(
            {
                **setting,
                "dt_ms": 50.0 / setting["substeps"],
                "fitness": [r[0] for r in rows],
                "seconds": [r[1] for r in rows],
                "valid": [r[2] for r in rows],
            }
        )
    reference = np.array(table[0]["fitness"])
    scale = float(np.mean(np.abs(reference)))
    for row in table:
        fitness = np.array(row["fitness"])
        row["mean_abs_error"] = float(np.mean(np.abs(fitness - reference)))
        row["relative_error"] = row["mean_abs_error"] / scale
        row["mean_cost_s"] = float(np.mean(row["seconds"]))
        row["max_cost_s"] = float(np.max(row["seconds"]))
        row["mean_fitness"] = float(np.mean(fitness))
    admissible = [r for r in table[1:] if r["relative_error"] <= TOLERANCE]
    chosen = min(admissible, key=lambda r: r["mean_cost_s"]) if admissible else None
    report = {
        "gaits": [g["name"] for g in gaits],
        "reference": REFERENCE,
        "mean_reference_fitness": scale,
        "tolerance": TOLERANCE,
        "table": table,
        "chosen": None
        if chosen is None
        else {k: chosen[k] for k in ("solver", "substeps", "iterations")},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=1))

    print(f"{n} gaits; mean reference fitness {scale:.2f}")
    print(
        "| solver | dt (ms) | iterations | mean fitness | mean abs error | error / ref "
        "| mean cost (ms) | max cost (ms) | invalid |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for row in table:
        iterations = row["iterations"] if row["solver"] == "quickstep" else "-"
        mark = " **(chosen)**" if chosen is row else (" (reference)" if row is table[0] else "")
        print(
            f"| {row['solver']}{mark} | {row['dt_ms']:g} | {iterations} | "
            f"{row['mean_fitness']:.1f} | {row['mean_abs_error']:.2f} | "
            f"{100 * row['relative_error']:.1f}% | {1000 * row['mean_cost_s']:.0f} | "
            f"{1000 * row['max_cost_s']:.0f} | {row['valid'].count(False)} |"
        )


if __name__ == "__main__":
    main()
