"""Are an experiment's champions real? Each best-of-run measured again, independently.

    python benchmarks/champion_check.py runs/healthy --json benchmarks/results/champions.json

For every finished run of DIR (evolve), its best-of-run genotype is measured:

- as recorded (the fitness selection saw);
- at the reference (dWorldStep at 1.25 ms, the mean of headings 0, 22.5, 45, 67.5);
- at the next finer step (0.625 ms, the same headings): is the reference converged?
- at the reference step with four other headings (11.25, 33.75, 56.25, 78.75): does
  the fitness survive perturbations the run never saw?
- at the reference with the other rolling-resistance model (``rows``, ODE's
  ``dContactRolling``): does the gait depend on how rolling resistance is modelled?
- at the reference with the other friction directions (``physics.friction_directions``:
  the contact frame's axes, or along the slip): does it depend on the friction
  pyramid's axes?
- as one trial at 5 ms and heading 0 (what the first default physics would have said);
- in MuJoCo (``snakebot.mujoco_engine``: the same body in another engine, its own
  contact model and integrator, the reference's four headings): does the gait
  transfer? Left out, with a note, where MuJoCo is not installed
  (``pip install 'snakegp[mujoco]'``).

A champion that keeps less than 80% of its recorded fitness in a check is an
artefact by that check.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

from snakebot import mujoco_engine
from snakebot.execution import make_executor
from snakebot.experiments.best_of_run import best_genotype
from snakebot.fidelity import (
    Fidelity,
    is_artefact_of,
    reference_fidelity,
    transfer_fidelity,
)
from snakebot.gp import Genotype, measure_genotype
from snakebot.store.directory import ExperimentDir


def checks(physics: Any, engines: bool = True) -> dict[str, Fidelity]:
    """The checks by column name; ``engines``: with the MuJoCo column."""
    reference = reference_fidelity(physics)
    other = tuple(h + 11.25 for h in reference.headings_deg)
    first_default = dataclasses.replace(physics, rolling_model="rows", substeps=10)
    mujoco = {"MuJoCo": transfer_fidelity(physics)} if engines else {}
    return {
        "reference": reference,
        "finer": reference_fidelity(physics, dt_s=0.000625),
        "other headings": dataclasses.replace(reference, headings_deg=other),
        "rows model": reference_fidelity(dataclasses.replace(physics, rolling_model="rows")),
        "other friction": reference_fidelity(
            dataclasses.replace(physics, friction_directions=_other_friction(physics))
        ),
        "5 ms, heading 0": Fidelity("single", dataclasses.replace(physics, substeps=10)),
        "first default (rows, 5 ms)": Fidelity("single", first_default),
        **mujoco,
    }


def _other_friction(physics: Any) -> str:
    return "axes" if physics.friction_directions == "slip" else "slip"


def _task(item: tuple[str, Fidelity]) -> float:
    xml, fidelity = item
    return measure_genotype(fidelity, Genotype.from_xml(xml)).fitness


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", type=Path)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--workers", type=int, default=0)
    parser.add_argument("--only", help="comma-separated column names to measure (default: all)")
    args = parser.parse_args()
    started = time.perf_counter()
    with ExperimentDir.open(args.directory) as exp:
        physics = exp.config().physics
        runs = [
            (r.key, float(r.best_fitness or 0), best_genotype(exp, r).to_xml())
            for r in exp.store.finished_runs()
        ]
    named = checks(physics, engines=mujoco_engine.available())
    if "MuJoCo" not in named:
        print(f"(no MuJoCo column: {mujoco_engine.INSTALL_HINT})")
    if args.only:
        wanted = [n.strip() for n in args.only.split(",")]
        unknown = [n for n in wanted if n not in named]
        if unknown:
            parser.error(f"--only: no column {unknown[0]!r} (columns: {', '.join(named)})")
        named = {n: named[n] for n in wanted}
    tasks = [(xml, f) for _key, _fit, xml in runs for f in named.values()]
    with make_executor(args.workers) as executor:
        values = executor.map(_task, tasks)
    rows = []
    for i, (key, recorded, _xml) in enumerate(runs):
        got = dict(zip(named, values[i * len(named) : (i + 1) * len(named)], strict=True))
        row: dict[str, Any] = {"run": key, "recorded": recorded, **got}
        if "MuJoCo" in got:  # the transferability column: MuJoCo's share of the record
            row["MuJoCo share"] = got["MuJoCo"] / recorded if recorded > 0 else None
        rows.append(row)
    share = ["MuJoCo share"] if "MuJoCo" in named else []
    print("| run | recorded | " + " | ".join([*named, *share]) + " |")
    print("|---|---|" + "---|" * (len(named) + len(share)))
    for r in rows:
        cells = [
            f"{r[n]:.1f}" + (" *" if is_artefact_of(r[n], r["recorded"]) else "") for n in named
        ]
        cells += ["" if r[n] is None else f"{r[n]:.0%}" for n in share]
        print(f"| {r['run']} | {r['recorded']:.1f} | " + " | ".join(cells) + " |")
    artefacts = {name: sum(is_artefact_of(r[name], r["recorded"]) for r in rows) for name in named}
    counts = ", ".join(f"{k} {v}/{len(rows)}" for k, v in artefacts.items())
    print(f"artefacts (keep < 80%): {counts}")
    print(f"({time.perf_counter() - started:.0f} s)")
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "directory": args.directory.name,
                    "checks": {k: v.describe() for k, v in named.items()},
                    "runs": rows,
                    "artefacts": artefacts,
                },
                indent=1,
            )
            + "\n"
        )


if __name__ == "__main__":
    main()
