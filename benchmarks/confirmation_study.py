"""The confirmation study of docs/physics.md: the chaos floor, and cheaper confirmations.

    python benchmarks/confirmation_study.py --out runs/confirmation-study           # all stages
    python benchmarks/confirmation_study.py --out runs/confirmation-study --report \\
        --json benchmarks/results/confirmation_study.json                          # tables only

Stages (each resumes where it stopped; results are kept in --out):

1. evolve: for every candidate confirmation, the paper's healthy protocol
   (``experiments/paper.yaml``, ``--runs`` runs, one seed for all candidates) with
   the screen of config_version 2 (one QuickStep trial at 10 ms) and the
   candidate's confirmation trials. Cost: core-s of every trial the run made
   (the store's ``trials.cpu_s``) per requested evaluation.
2. champions: every best-of-run measured as recorded, at the reference
   (dWorldStep 1.25 ms, mean of headings 0/22.5/45/67.5) of its own friction
   model, at a step half as long, at four unseen headings, under the other
   rolling model and under the other friction model; an artefact keeps < 80%.
3. racing audit: every individual a racing confirmation stopped, measured in
   full; a wrong stop is one whose full mean would have entered its
   generation's top max(elitism, 1).
4. chaos: a population of real genotypes (distinct full-fidelity individuals
   of the first candidate's runs, evenly spread over their fitness ranks)
   measured with 8 trials started 1e-9 rad apart, and with 4 headings 22.5 deg
   apart, at every candidate's confirmation physics: per-trial spread
   (std / mean), the standard error of a k-trial mean, the winner's curse of
   picking the best by a k-trial mean, and each candidate's agreement with the
   reference.

Costs are CPU seconds of the simulating thread, so other work on the machine
changes them little.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sqlite3
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from champion_check import checks as champion_checks  # noqa: E402
from fidelity_study import Measurements, agreement, key_of  # noqa: E402

from snakebot.config import (  # noqa: E402
    ExperimentConfig,
    from_mapping,
    load_yaml,
    merge,
    with_version_defaults,
)
from snakebot.execution import make_executor  # noqa: E402
from snakebot.experiments.best_of_run import best_genotype  # noqa: E402
from snakebot.experiments.evolve import run_evolve  # noqa: E402
from snakebot.fidelity import Fidelity, full_fidelity, is_artefact_of  # noqa: E402
from snakebot.gp import Genotype, measure_genotype  # noqa: E402
from snakebot.store.directory import ExperimentDir  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CHAOS_RAD = 1e-9
CHAOS_STEP_DEG = math.degrees(CHAOS_RAD)
CHAOS_SAMPLES = 8

QS = {"solver": "quickstep"}
RACING = {"racing": True}
CHAOS4 = {"trials": 4, "heading_step_deg": CHAOS_STEP_DEG}
#: name -> (physics of the confirmation trials, fidelity overrides, what it tests)
CANDIDATES: dict[str, tuple[dict[str, Any], dict[str, Any], str]] = {
    "v2": ({}, {}, "config_version 2: dWorldStep 1.25 ms, 4 headings 22.5 deg apart"),
    "v2-racing": ({}, RACING, "the same trials, racing"),
    "step2.5-racing": ({"substeps": 20}, RACING, "dWorldStep 2.5 ms, 4 headings, racing"),
    "qs1.25-it20-racing": ({**QS, "iterations": 20}, RACING, "QuickStep 1.25 ms, 20 it."),
    "qs2.5-it50-racing": ({**QS, "substeps": 20, "iterations": 50}, RACING, "QuickStep 2.5 ms"),
    "slip-qs1.25-chaos-racing": (
        {**QS, "iterations": 20, "friction_directions": "slip"},
        {**RACING, **CHAOS4},
        "isotropic friction, QuickStep 1.25 ms, 4 chaos samples 1e-9 rad apart, racing",
    ),
    "slip-step1.25-chaos-racing": (
        {"friction_directions": "slip"},
        {**RACING, **CHAOS4},
        "isotropic friction, dWorldStep 1.25 ms, 4 chaos samples, racing",
    ),
}


def candidate_config(name: str, args: argparse.Namespace) -> ExperimentConfig:
    physics, fidelity, _ = CANDIDATES[name]
    base = load_yaml(ROOT / "experiments" / "paper.yaml")
    data = merge(
        base,
        {
            "name": f"confirm-{name}",
            "seed": args.seed,
            "runs": args.runs,
            "workers": args.workers,
            "config_version": 2,
            "physics": physics,
            "fidelity": fidelity,
        },
    )
    # every candidate is version 2 with its changes: what it means stays fixed
    config = from_mapping(ExperimentConfig, with_version_defaults(data))
    config.validate()
    return config


def run_dir(args: argparse.Namespace, name: str) -> Path:
    return args.out / "evolve" / name


def evolved(args: argparse.Namespace, name: str) -> bool:
    """Whether every run of the candidate's experiment has finished."""
    if not (run_dir(args, name) / "store.sqlite").exists():
        return False
    done = query(args, name, "SELECT count(*) AS n FROM runs WHERE status = 'finished'")
    return done[0]["n"] == args.runs


# -- stage 1 ----------------------------------------------------------------------------


def stage_evolve(args: argparse.Namespace, executor: Any) -> None:
    for name in args.candidates:
        out = run_dir(args, name)
        if evolved(args, name):
            continue
        started = time.perf_counter()
        print(f"[evolve] {name}", flush=True)
        config = candidate_config(name, args)
        run_evolve(config, out, executor, resume=(out / "store.sqlite").exists()).close()
        print(f"[evolve] {name} done in {time.perf_counter() - started:.0f} s", flush=True)


def query(args: argparse.Namespace, name: str, sql: str) -> list[dict[str, Any]]:
    """Rows of a candidate's store, read-only."""
    path = run_dir(args, name) / "store.sqlite"
    with contextlib.closing(sqlite3.connect(f"file:{path}?mode=ro", uri=True)) as db:
        db.row_factory = sqlite3.Row
        return [dict(r) for r in db.execute(sql)]


def cost(args: argparse.Namespace, name: str) -> dict[str, Any]:
    gens = query(args, name, "SELECT requested, simulated, cpu_s, extra FROM generations")
    trials = query(args, name, "SELECT fidelity, cpu_s FROM trials")
    requested = sum(g["requested"] for g in gens)
    screen = [t["cpu_s"] for t in trials if t["fidelity"] == "screen"]
    confirm = [t["cpu_s"] for t in trials if t["fidelity"] != "screen"]
    extras = [json.loads(g["extra"]) for g in gens]
    return {
        "requested": requested,
        "screens": len(screen),
        "confirmations": sum(e.get("confirmed", 0) for e in extras),
        "confirmation_trials": sum(1 for t in trials if "#" in t["fidelity"])
        # without racing, every confirmation measured all of the fidelity's trials
        or candidate_config(name, args).fidelity.trials
        * sum(e.get("confirmed", 0) for e in extras),
        "stopped": sum(e.get("stopped", 0) for e in extras),
        "screen_core_s": math.fsum(screen),
        "confirm_core_s": math.fsum(confirm),
        "core_s_per_requested": (math.fsum(screen) + math.fsum(confirm)) / requested,
    }


# -- stage 2 ----------------------------------------------------------------------------


def champion_settings(config: ExperimentConfig) -> dict[str, Fidelity]:
    physics = config.physics
    named = champion_checks(physics)
    keep = {
        k: named[k]
        for k in ("reference", "finer", "other headings", "rows model", "other friction")
    }
    keep["as evolved"] = full_fidelity(config)
    return keep


def _task(item: tuple[str, Fidelity]) -> float:
    xml, fidelity = item
    return measure_genotype(fidelity, Genotype.from_xml(xml)).fitness


def stage_champions(args: argparse.Namespace, executor: Any) -> None:
    for name in args.candidates:
        path = run_dir(args, name) / "champions.json"
        if path.exists():
            continue
        config = candidate_config(name, args)
        with ExperimentDir.open(run_dir(args, name)) as exp:
            runs = [
                (r.key, float(r.best_fitness or 0), best_genotype(exp, r).to_xml())
                for r in exp.store.finished_runs()
            ]
        named = champion_settings(config)
        print(f"[champions] {name}: {len(runs)} x {len(named)}", flush=True)
        values = executor.map(_task, [(xml, f) for _k, _f, xml in runs for f in named.values()])
        rows = []
        for i, (key, recorded, _xml) in enumerate(runs):
            got = dict(zip(named, values[i * len(named) : (i + 1) * len(named)], strict=True))
            rows.append({"run": key, "recorded": recorded, **got})
        path.write_text(json.dumps(rows, indent=1) + "\n")


# -- stage 3 ----------------------------------------------------------------------------


def stage_audit(args: argparse.Namespace, executor: Any) -> None:
    for name in args.candidates:
        config = candidate_config(name, args)
        path = run_dir(args, name) / "racing_audit.json"
        if not config.fidelity.racing or path.exists():
            continue
        n = max(config.evolution.elitism, 1)
        items = []
        raced = {
            r["tables_hash"]
            for r in query(args, name, "SELECT tables_hash FROM trials WHERE fidelity = 'full#0'")
        }
        done = {
            r["tables_hash"]
            for r in query(args, name, "SELECT tables_hash FROM trials WHERE fidelity = 'full'")
        }
        with ExperimentDir.open(run_dir(args, name)) as exp:
            db = exp.store
            for run in db.finished_runs():
                for gen, rows in _by_generation(db.individuals(run.key)).items():
                    full = sorted((r.fitness for r in rows if r.fidelity == "full"), reverse=True)
                    threshold = full[n - 1] if len(full) >= n else -math.inf
                    seen = set()
                    for r in rows:
                        h = r.tables_hash
                        if h in raced and h not in done and r.fidelity != "full" and h not in seen:
                            seen.add(h)
                            items.append((run.key, gen, h, r.genotype_xml, threshold))
        fid = full_fidelity(config)
        print(f"[audit] {name}: {len(items)} stopped individuals", flush=True)
        values = executor.map(_task, [(xml, fid) for *_x, xml, _t in items])
        out = [
            {"run": k, "generation": g, "hash": h, "threshold": t, "full": v, "wrong_stop": v >= t}
            for (k, g, h, _x, t), v in zip(items, values, strict=True)
        ]
        path.write_text(json.dumps(out, indent=1) + "\n")


def _by_generation(rows: list[tuple[int, Any]]) -> dict[int, list[Any]]:
    out: dict[int, list[Any]] = {}
    for gen, rec in rows:
        out.setdefault(gen, []).append(rec)
    return out


# -- stage 4 ----------------------------------------------------------------------------


def chaos_population(args: argparse.Namespace) -> dict[str, tuple[str, str]]:
    path = args.out / "chaos_population.json"
    if path.exists():
        return {k: tuple(v) for k, v in json.loads(path.read_text()).items()}  # type: ignore[misc]
    rows = query(
        args,
        args.candidates[0],
        "SELECT genotype_xml, fitness FROM individuals "
        "WHERE fidelity = 'full' ORDER BY fitness DESC",
    )
    distinct: dict[str, tuple[str, str]] = {}
    for r in rows:  # best first
        sexprs = Genotype.from_xml(r["genotype_xml"]).sexprs()
        distinct.setdefault(key_of(sexprs), sexprs)
    # evenly spread over the fitness ranks, the best included: early tops to champions
    keys = list(distinct)
    ranks = np.unique(np.linspace(0, len(keys) - 1, args.chaos_genotypes).round().astype(int))
    picked = {keys[i]: distinct[keys[i]] for i in ranks}
    path.write_text(json.dumps(picked, indent=1) + "\n")
    return picked


def chaos_settings(args: argparse.Namespace) -> dict[str, Fidelity]:
    """Per distinct confirmation physics: 8 chaos samples and 4 headings."""
    out: dict[str, Fidelity] = {}
    for name in args.candidates:
        physics = candidate_config(name, args).physics
        label = _physics_label(physics)
        chaos = tuple(j * CHAOS_STEP_DEG for j in range(CHAOS_SAMPLES))
        out[f"{label} chaos"] = Fidelity(f"{label} chaos", physics, chaos)
        out[f"{label} headings"] = Fidelity(f"{label} headings", physics, (0.0, 22.5, 45.0, 67.5))
    return out


def _physics_label(p: Any) -> str:
    dt = 1000 * p.control_dt / p.substeps
    solver = "step" if p.solver == "step" else f"qs-it{p.iterations}"
    return f"{solver} {dt:g}ms {p.friction_directions}"


def stage_chaos(args: argparse.Namespace, executor: Any, m: Measurements) -> None:
    population = chaos_population(args)
    settings = chaos_settings(args)
    print(f"[chaos] {len(population)} genotypes x {len(settings)} settings", flush=True)
    m.fill(executor, population, settings, chunk=16)


def chaos_report(args: argparse.Namespace, m: Measurements) -> dict[str, Any]:
    population = chaos_population(args)
    settings = chaos_settings(args)
    reference = next(s for s in settings if s.startswith("step 1.25ms axes headings"))
    ref = {k: _mean_of(m.data[k, reference]) for k in population}
    rng = np.random.default_rng(0)
    out: dict[str, Any] = {}
    for name in settings:
        rows = [m.data[k, name] for k in population if (k, name) in m.data]
        if len(rows) < len(population):
            continue
        cvs, errors, cpu = [], [], []
        for trials in rows:
            f = np.array([t["fitness"] if t["valid"] else 0.0 for t in trials])
            cpu += [t["cpu_s"] for t in trials]
            if f.mean() > 5:  # a spread of a fitness near 0 means nothing
                cvs.append(f.std(ddof=1) / f.mean())
                errors += list(np.abs(f - f.mean()) / f.mean())
        k4 = [_mean_of(m.data[k, name][:4]) for k in population]
        curse = winners_curse(rows, rng)
        out[name] = {
            "genotypes": len(cvs),
            "spread_median": float(np.median(cvs)),
            "spread_p90": float(np.percentile(cvs, 90)),
            "single_trial_error_median": float(np.median(errors)),
            "single_trial_error_p90": float(np.percentile(errors, 90)),
            "se_of_mean": {k: float(np.median(cvs)) / math.sqrt(k) for k in (1, 2, 4, 8)},
            "winners_curse": curse,
            "cpu_s_per_trial": float(np.mean(cpu)),
            "agreement_k4_vs_reference": agreement(k4, [ref[k] for k in population]),
        }
    return out


def _mean_of(trials: list[dict[str, Any]]) -> float:
    if not all(t["valid"] for t in trials):
        return 0.0
    return math.fsum(t["fitness"] for t in trials) / len(trials)


def winners_curse(rows: list[list[dict[str, Any]]], rng: np.random.Generator) -> dict[str, float]:
    """Mean excess of the best genotype's k-trial mean over its all-trial mean, when the
    best is picked by k-trial means (bootstrap over which trials), as a share."""
    f = np.array([[t["fitness"] if t["valid"] else 0.0 for t in trials] for trials in rows])
    out = {}
    for k in (1, 2, 4):
        excess = []
        for _ in range(400):
            pick = np.array([rng.choice(f.shape[1], k, replace=False) for _ in f])
            means = np.take_along_axis(f, pick, axis=1).mean(axis=1)
            best = int(np.argmax(means))
            excess.append((means[best] - f[best].mean()) / max(f[best].mean(), 1e-9))
        out[str(k)] = float(np.mean(excess))
    return out


# -- report -----------------------------------------------------------------------------


def report(args: argparse.Namespace, m: Measurements) -> dict[str, Any]:
    data: dict[str, Any] = {
        "candidates": {},
        "arguments": {
            "seed": args.seed,
            "runs": args.runs,
            "chaos_genotypes": args.chaos_genotypes,
        },
    }
    for name in args.candidates:
        if not evolved(args, name):
            continue
        entry: dict[str, Any] = {
            "what": CANDIDATES[name][2],
            "physics": CANDIDATES[name][0],
            "fidelity": CANDIDATES[name][1],
            "cost": cost(args, name),
        }
        champions = run_dir(args, name) / "champions.json"
        if champions.exists():
            rows = json.loads(champions.read_text())
            entry["champions"] = rows
            checks = [k for k in rows[0] if k not in ("run", "recorded")]
            entry["artefacts"] = {
                c: sum(is_artefact_of(r[c], r["recorded"]) for r in rows) for c in checks
            }
        audit = run_dir(args, name) / "racing_audit.json"
        if audit.exists():
            rows = json.loads(audit.read_text())
            entry["racing_audit"] = {
                "stopped": len(rows),
                "wrong_stops": sum(r["wrong_stop"] for r in rows),
            }
        data["candidates"][name] = entry
    base = data["candidates"].get("v2", {}).get("cost", {}).get("core_s_per_requested")
    for entry in data["candidates"].values():
        if base:
            entry["cost"]["relative_to_v2"] = entry["cost"]["core_s_per_requested"] / base
    if (args.out / "chaos_population.json").exists():
        data["chaos"] = chaos_report(args, m)
    return data


def print_tables(data: dict[str, Any]) -> None:
    print(
        "| candidate | requested | confirmations | trials | stopped | core-s/req | x v2 | "
        "artefacts (ref, half step, headings, rows, friction) | wrong stops |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, e in data["candidates"].items():
        c = e["cost"]
        a = e.get("artefacts", {})
        n = len(e.get("champions", []))
        arts = ", ".join(
            f"{a.get(k, '-')}"
            for k in ("reference", "finer", "other headings", "rows model", "other friction")
        )
        audit = e.get("racing_audit")
        wrong = f"{audit['wrong_stops']}/{audit['stopped']}" if audit else "-"
        print(
            f"| {name} | {c['requested']} | {c['confirmations']} | {c['confirmation_trials']} | "
            f"{c['stopped']} | {c['core_s_per_requested']:.4f} | "
            f"{c.get('relative_to_v2', float('nan')):.2f} | {arts} of {n} | {wrong} |"
        )
    if "chaos" in data:
        print(
            "\n| setting | spread median | p90 | 1-trial error median | p90 | curse k=1/2/4 | "
            "cpu s/trial | order agreement (k=4 vs ref) |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for name, c in data["chaos"].items():
            w = c["winners_curse"]
            print(
                f"| {name} | {c['spread_median']:.3f} | {c['spread_p90']:.3f} | "
                f"{c['single_trial_error_median']:.3f} | {c['single_trial_error_p90']:.3f} | "
                f"{w['1']:.2f}/{w['2']:.2f}/{w['4']:.2f} | {c['cpu_s_per_trial']:.3f} | "
                f"{c['agreement_k4_vs_reference'].get('pairs_agree', float('nan')):.3f} |"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/confirmation-study"))
    parser.add_argument("--candidates", nargs="*", default=list(CANDIDATES))
    parser.add_argument("--stages", nargs="*", default=["evolve", "champions", "audit", "chaos"])
    parser.add_argument("--seed", type=int, default=4242)
    parser.add_argument("--runs", type=int, default=4)
    parser.add_argument("--chaos-genotypes", type=int, default=30)
    parser.add_argument("--workers", type=int, default=0)
    parser.add_argument("--report", action="store_true", help="only print the tables")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    m = Measurements(args.out / "chaos.jsonl")
    if not args.report:
        with make_executor(args.workers) as executor:
            for stage in args.stages:
                if stage == "chaos":
                    stage_chaos(args, executor, m)
                else:
                    {"evolve": stage_evolve, "champions": stage_champions, "audit": stage_audit}[
                        stage
                    ](args, executor)
    data = report(args, m)
    print_tables(data)
    if args.json:
        args.json.write_text(json.dumps(data, indent=1) + "\n")


if __name__ == "__main__":
    main()
