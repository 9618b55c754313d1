"""One trial, two engines: the reference gaits in ODE and in MuJoCo, side by side.

    .venv/bin/python benchmarks/bench_engines.py --json benchmarks/results/engines.json

For each reference gait (the serpenoid, a straight body at rest, the in-phase
rolling arc, a limp body), the same angle tables run in both engines at their
reference settings: ODE by dWorldStep at 1.25 ms (``snakebot.fidelity.reference_fidelity``)
and MuJoCo at its own step (``snakebot.mujoco_engine.TIMESTEP_S``), each the mean
of the reference's four headings, with the gait class of each engine's own
recording (``snakebot.gp.recorded_trial``). It prints the agreement table and the
cost, core-seconds per trial (the simulating thread's CPU time), of both engines in
this one run. Needs MuJoCo (``pip install 'snakegp[mujoco]'``). About two minutes.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from snakebot import mujoco_engine
from snakebot.config import PhysicsConfig
from snakebot.fidelity import Fidelity, reference_fidelity, transfer_fidelity
from snakebot.gp import angle_tables, genotype_from_sexprs, recorded_trial
from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables

#: The fitness of a gait that goes somewhere agrees when the engines are within this
#: share of ODE's; a gait that goes nowhere when both stay below STILL.
TOLERANCE = 0.15
STILL = 1.0


def gaits(physics: PhysicsConfig) -> dict[str, tuple[np.ndarray, np.ndarray, tuple[int, ...]]]:
    """Name -> (pitch, yaw, damaged segments)."""
    zero = np.zeros((physics.control_steps, physics.joints))
    arc = genotype_from_sexprs("(sin time)", "(cos time)")
    return {
        "serpenoid 0.5,0.25,0.31416,0.7,1.5708": (
            *serpenoid_tables(*REFERENCE_SERPENOID, physics),
            (),
        ),
        "straight body at rest": (zero, zero.copy(), ()),
        "rolling arc (sin time), (cos time)": (*angle_tables(arc, physics), ()),
        "limp body (serpenoid, every joint limp)": (
            *serpenoid_tables(*REFERENCE_SERPENOID, physics),
            tuple(range(physics.joints)),
        ),
    }


def agree(ode: float, mujoco: float) -> bool:
    if max(ode, mujoco) < STILL:
        return True
    return abs(mujoco - ode) <= TOLERANCE * ode


def measure(
    fidelity: Fidelity, pitch: np.ndarray, yaw: np.ndarray, damaged: tuple[int, ...]
) -> dict[str, Any]:
    trial = recorded_trial(fidelity, pitch, yaw, damaged)
    return {
        "fitness": trial.result.fitness,
        "direction_deg": trial.result.direction_deg,
        "gait": trial.gait,
        "valid": trial.result.valid,
        "core_s_per_trial": trial.result.cpu_seconds / fidelity.trials,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    mujoco_engine.require()
    physics = PhysicsConfig()
    engines = {"ode": reference_fidelity(physics), "mujoco": transfer_fidelity(physics)}
    rows = []
    for name, (pitch, yaw, damaged) in gaits(physics).items():
        got = {e: measure(f, pitch, yaw, damaged) for e, f in engines.items()}
        o, m = got["ode"], got["mujoco"]
        rows.append(
            {
                "gait": name,
                **{f"{e}_{k}": v for e, r in got.items() for k, v in r.items()},
                "share": m["fitness"] / o["fitness"] if o["fitness"] >= STILL else None,
                "same_class": o["gait"] == m["gait"],
                "fitness_agrees": agree(o["fitness"], m["fitness"]),
            }
        )
    print(
        "| gait | ODE fitness | MuJoCo fitness | MuJoCo / ODE | ODE class | MuJoCo class "
        "| ODE direction | MuJoCo direction |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        share = "" if r["share"] is None else f"{r['share']:.2f}"
        print(
            f"| {r['gait']} | {r['ode_fitness']:.1f} | {r['mujoco_fitness']:.1f} | {share} | "
            f"{r['ode_gait']} | {r['mujoco_gait']} | {r['ode_direction_deg']:.0f} | "
            f"{r['mujoco_direction_deg']:.0f} |"
        )
    cost = {e: float(np.mean([r[f"{e}_core_s_per_trial"] for r in rows])) for e in engines}
    print(
        f"core-seconds per trial (mean over the gaits): ODE {cost['ode']:.3f} "
        f"(dWorldStep {1000 * physics.control_dt / engines['ode'].physics.substeps:g} ms), "
        f"MuJoCo {cost['mujoco']:.3f} ({1000 * mujoco_engine.TIMESTEP_S:g} ms, "
        f"MuJoCo {mujoco_engine.version()}); MuJoCo / ODE {cost['mujoco'] / cost['ode']:.2f}"
    )
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "engines": {e: f.describe() for e, f in engines.items()},
                    "mujoco_version": mujoco_engine.version(),
                    "tolerance": TOLERANCE,
                    "still": STILL,
                    "gaits": rows,
                    "core_s_per_trial": cost,
                },
                indent=1,
                default=_plain,
            )
            + "\n"
        )


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    raise TypeError(type(value))


if __name__ == "__main__":
    main()
