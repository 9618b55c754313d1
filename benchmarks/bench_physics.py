"""Physics benchmark: trials/s and microseconds per physics step for the benchmark
gaits, through Python (snakebot.physics) and from the C++-only loop over the same
core (snakebot-core-bench), so that the binding's overhead is visible.

    .venv/bin/python benchmarks/bench_physics.py [--trials 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time
from pathlib import Path

import snakebot
from snakebot.config import PhysicsConfig
from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables, simulate

GAITS = {
    "reference_serpenoid": REFERENCE_SERPENOID,
    "flat_lateral_wave": (0.5, 0.0, 0.31416, 0.7, 0.0),
}


def core_bench_binary() -> Path:
    # Installed beside the compiled module (also in an editable install).
    return Path(snakebot._core.__file__).with_name("snakebot-core-bench")


def python_loop(physics: PhysicsConfig, trials: int) -> list[dict]:
    rows = []
    for name, params in GAITS.items():
        pitch, yaw = serpenoid_tables(*params, physics)
        start = time.perf_counter()
        steps = 0
        for _ in range(trials):
            result = simulate(pitch, yaw, physics)
            steps += result.physics_steps
        seconds = time.perf_counter() - start
        rows.append(
            {
                "gait": name,
                "trials": trials,
                "trials_per_s": trials / seconds,
                "us_per_physics_step": 1e6 * seconds / steps,
                "fitness": result.fitness,
            }
        )
    return rows


def cpp_loop(physics: PhysicsConfig, trials: int) -> list[dict]:
    binary = core_bench_binary()
    if not binary.exists():
        return []
    out = subprocess.run(
        [
            str(binary),
            f"solver={physics.solver}",
            f"substeps={physics.substeps}",
            f"iterations={physics.iterations}",
            f"trials={trials}",
            f"rolling_friction={physics.rolling_friction}",
        ],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    physics = PhysicsConfig()
    report = {
        "physics": {
            "solver": physics.solver,
            "substeps": physics.substeps,
            "iterations": physics.iterations,
        },
        "python": python_loop(physics, args.trials),
        "cpp": cpp_loop(physics, args.trials),
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"physics: {physics.solver}, {physics.substeps} substeps, ODE {snakebot.ode_version()}")
    print(f"{'gait':22} {'loop':7} {'trials/s':>9} {'us/step':>9} {'fitness':>9}")
    for loop in ("python", "cpp"):
        for row in report[loop]:
            print(
                f"{row['gait']:22} {loop:7} {row['trials_per_s']:9.2f} "
                f"{row['us_per_physics_step']:9.1f} {row['fitness']:9.3f}"
            )


if __name__ == "__main__":
    main()
