"""The fidelity study of docs/physics.md: what evolution does with each physics setting.

    python benchmarks/fidelity_study.py --out runs/fidelity-study            # all stages
    python benchmarks/fidelity_study.py --out runs/fidelity-study --report \
        --json benchmarks/results/fidelity_study.json                        # tables only

Stages (each resumes where it stopped; results are kept in --out):

1. evolve: for every candidate, an evolve experiment (``--runs`` runs of
   population ``--population`` for ``--generations`` generations) under it.
2. robustness: every best-of-run and the top 10 of each run's last generation,
   re-measured at the reference of the candidate's rolling model (dWorldStep at
   1.25 ms, mean of four headings). An artefact keeps less than 80% of the
   fitness that selection saw.
3. population: a benchmark population drawn from the runs of stage 1 (early,
   middle and late generations, best-of-runs), random programs from G, the
   reference serpenoid and a flat lateral wave, saved to
   ``population.json``, measured at every candidate's settings and at the
   references, and at the next finer step (0.625 ms) as the noise floor:
   pairwise order agreement, Spearman and Kendall correlation, top-10%
   overlap, mean error, invalid trials and CPU seconds per evaluation.

Costs are CPU seconds of the simulating thread (``TrialResult.cpu_seconds``),
so another process on the other core changes them little.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from snakebot.config import ExperimentConfig, from_mapping, load_yaml, merge
from snakebot.execution import make_executor
from snakebot.experiments.evolve import run_evolve
from snakebot.fidelity import (
    Fidelity,
    full_fidelity,
    is_artefact,
    measure,
    reference_fidelity,
    screen_fidelity,
)
from snakebot.gp import Genotype, angle_tables, genotype_from_sexprs, ramped_population
from snakebot.grammar.cfg import context_free_grammar
from snakebot.store.directory import ExperimentDir

ROOT = Path(__file__).resolve().parent.parent
PAIR_MARGIN = 1.0  # pairs whose reference fitnesses differ by more than this are compared

#: name -> (physics overrides, fidelity overrides, what it tests)
CANDIDATES: dict[str, tuple[dict[str, Any], dict[str, Any], str]] = {
    "rows-5ms": ({"rolling_model": "rows", "substeps": 10}, {}, "the old default"),
    "rows-2.5ms": ({"rolling_model": "rows", "substeps": 20}, {}, "a finer step"),
    "rows-5ms-soft": (
        {"rolling_model": "rows", "substeps": 10, "contact_erp": 0.1, "contact_cfm": 1e-3},
        {},
        "softer contacts",
    ),
    "torque-5ms": ({"rolling_model": "torque", "substeps": 10}, {}, "explicit rolling torque"),
    "torque-10ms": ({"rolling_model": "torque", "substeps": 5}, {}, "torque, coarser step"),
    "torque-5ms-k2": (
        {"rolling_model": "torque", "substeps": 10},
        {"trials": 2, "heading_step_deg": 45.0},
        "noise: mean of 2 headings",
    ),
    "mf-torque10/torque2.5k2": (
        {"rolling_model": "torque", "substeps": 20},
        {"trials": 2, "heading_step_deg": 45.0, "screen_substeps": 5},
        "multi-fidelity: screen torque 10 ms, confirm torque 2.5 ms x 2 headings",
    ),
    "mf-qs10/torque2.5k2": (
        {"rolling_model": "torque", "substeps": 20},
        {"trials": 2, "heading_step_deg": 45.0, "screen_substeps": 5, "screen_solver": "quickstep"},
        "multi-fidelity: screen QuickStep 10 ms, confirm torque 2.5 ms x 2 headings",
    ),
    "mf-rows10/rows2.5k2": (
        {"rolling_model": "rows", "substeps": 20},
        {"trials": 2, "heading_step_deg": 45.0, "screen_substeps": 5},
        "multi-fidelity: screen rows 10 ms, confirm rows 2.5 ms x 2 headings",
    ),
    "mf-torque10/ref": (
        {"rolling_model": "torque", "substeps": 40},
        {"trials": 4, "heading_step_deg": 22.5, "screen_substeps": 5},
        "multi-fidelity: screen torque 10 ms, confirm at the reference",
    ),
}
#: Settings measured on the benchmark population only (cost, not evolution).
EXTRA_SETTINGS: dict[str, dict[str, Any]] = {
    "rows-5ms-reserve4MiB": {
        "rolling_model": "rows",
        "substeps": 10,
        "step_memory_reserve": 1 << 22,
    },
    "qs-10ms-torque": {"rolling_model": "torque", "substeps": 5, "solver": "quickstep"},
}
FLAT_WAVE = ("0", "(* 0.5 (sin (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id))))")
REFERENCE_GAIT = (
    "(* 0.5 (* 0.5 (sin (+ (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id)) 1.5708))))",
    "(* 0.5 (sin (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id))))",
)


#: What a candidate does not say is this (the physics and fidelity of the study's time,
#: spelled out so that the candidates mean the same whatever today's defaults are).
CANDIDATE_BASE = {
    "physics": {"solver": "step", "substeps": 10, "rolling_model": "rows"},
    "fidelity": {
        "trials": 1,
        "heading_step_deg": 22.5,
        "aggregate": "mean",
        "screen_substeps": 0,
        "screen_rolling_model": "same",
        "screen_solver": "same",
    },
}


def candidate_config(name: str, base: dict[str, Any], args: argparse.Namespace) -> ExperimentConfig:
    physics, fidelity, _ = CANDIDATES[name]
    physics = {**CANDIDATE_BASE["physics"], **physics}
    fidelity = {**CANDIDATE_BASE["fidelity"], **fidelity}
    data = merge(
        base,
        {
            "name": f"study-{name}",
            "seed": args.seed,
            "runs": args.runs,
            "workers": args.workers,
            "physics": physics,
            "fidelity": fidelity,
            "evolution": {"population": args.population, "max_generations": args.generations},
        },
    )
    config = from_mapping(ExperimentConfig, data)
    config.validate()
    return config


def base_config() -> dict[str, Any]:
    """The paper's protocol with its loop settings (Table 1), the physics left to candidates."""
    data = load_yaml(ROOT / "experiments" / "paper.yaml")
    data.pop("physics", None)
    return data


# -- stage 1 ----------------------------------------------------------------------------


def stage_evolve(args: argparse.Namespace, executor: Any) -> None:
    base = base_config()
    for name in args.candidates:
        out = args.out / "evolve" / slug(name)
        config = candidate_config(name, base, args)
        resume = (out / "store.sqlite").exists()
        if resume and (out / "summary.json").exists():
            continue
        started = time.perf_counter()
        print(f"[evolve] {name}", flush=True)
        run_evolve(config, out, executor, resume=resume).close()
        print(f"[evolve] {name} done in {time.perf_counter() - started:.0f} s", flush=True)


def slug(name: str) -> str:
    return name.replace("/", "_")


# -- measuring genotypes at settings through the executor -------------------------------


def _measure_task(task: tuple[str, str, Fidelity]) -> list[dict[str, Any]]:
    """Per-heading results of one genotype at one fidelity (module level: it pickles)."""
    horizontal, vertical, fidelity = task
    g = genotype_from_sexprs(horizontal, vertical)
    p = fidelity.physics
    pitch, yaw = angle_tables(g, p)
    out = []
    for heading in fidelity.headings_deg:
        single = dataclasses.replace(fidelity, headings_deg=(heading,))
        (r,) = measure(single, pitch[None], yaw[None], ())
        out.append(
            {
                "heading": heading,
                "fitness": r.fitness,
                "valid": r.valid,
                "cpu_s": r.cpu_seconds,
                "direction_deg": r.direction_deg,
            }
        )
    return out


def aggregate(trials: list[dict[str, Any]], how: str) -> tuple[float, bool, float]:
    """(fitness, valid, cpu seconds) of a fitness measured over these trials."""
    cpu = sum(t["cpu_s"] for t in trials)
    if not all(t["valid"] for t in trials):
        return 0.0, False, cpu
    values = [t["fitness"] for t in trials]
    return (min(values) if how == "min" else math.fsum(values) / len(values)), True, cpu


class Measurements:
    """(genotype key, setting) -> per-heading trials, appended to a JSON-lines file."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.data: dict[tuple[str, str], list[dict[str, Any]]] = {}
        if path.exists():
            for line in path.read_text().splitlines():
                row = json.loads(line)
                self.data[row["key"], row["setting"]] = row["trials"]

    def fill(
        self,
        executor: Any,
        genotypes: dict[str, tuple[str, str]],
        settings: dict[str, Fidelity],
        chunk: int = 64,
    ) -> None:
        # Genotype by genotype, every setting in turn: whatever else the machine does
        # at a time weighs on every setting alike (the costs are compared).
        todo = [(k, s) for k in genotypes for s in settings if (k, s) not in self.data]
        for start in range(0, len(todo), chunk):
            part = todo[start : start + chunk]
            tasks = [(*genotypes[k], settings[s]) for k, s in part]
            with self.path.open("a") as fh:
                for (k, s), trials in zip(part, executor.map(_measure_task, tasks), strict=True):
                    self.data[k, s] = trials
                    fh.write(json.dumps({"key": k, "setting": s, "trials": trials}) + "\n")
            print(f"  measured {min(start + chunk, len(todo))}/{len(todo)}", flush=True)

    def fitness(self, key: str, setting: Fidelity) -> tuple[float, bool, float]:
        return aggregate(self.data[key, setting.name], setting.aggregate)


def _sexprs(record: Any) -> tuple[str, str]:
    return Genotype.from_xml(record.genotype_xml).sexprs()


def key_of(sexprs: tuple[str, str]) -> str:
    return f"{sexprs[0]} | {sexprs[1]}"


# -- stage 2 ----------------------------------------------------------------------------


def _model_name(config: ExperimentConfig) -> str:
    p, default = config.physics, type(config.physics)()
    soft = (p.contact_erp, p.contact_cfm) != (default.contact_erp, default.contact_cfm)
    return p.rolling_model + (f"-erp{p.contact_erp:g}-cfm{p.contact_cfm:g}" if soft else "")


def reference_for(config: ExperimentConfig) -> Fidelity:
    ref = reference_fidelity(config.physics)
    return dataclasses.replace(ref, name=f"reference-{_model_name(config)}")


def finer_for(config: ExperimentConfig) -> Fidelity:
    ref = reference_fidelity(config.physics, dt_s=0.000625)
    return dataclasses.replace(ref, name=f"finer-{_model_name(config)}")


def evolved_checks(args: argparse.Namespace, name: str) -> list[dict[str, Any]]:
    """The best-of-run and the top 10 of the last generation of every run of a candidate."""
    exp = ExperimentDir.open(args.out / "evolve" / slug(name))
    rows = []
    for run in exp.store.finished_runs():
        last = exp.store.individuals(run.key, run.last_generation)
        ranked = sorted(last, key=lambda gr: (-gr[1].fitness, gr[1].idx))
        seen: set[str] = set()
        for rank, (_, ind) in enumerate(ranked):
            g = Genotype.from_xml(ind.genotype_xml)
            key = key_of(g.sexprs())
            if key in seen:
                continue
            seen.add(key)
            rows.append(
                {
                    "candidate": name,
                    "run": run.key,
                    "rank": len(seen) - 1,
                    "champion": rank == 0,
                    "key": key,
                    "sexprs": g.sexprs(),
                    "recorded": ind.fitness,
                    "fidelity": ind.fidelity,
                }
            )
            if len(seen) >= 10:
                break
    return rows


def stage_robustness(args: argparse.Namespace, executor: Any, m: Measurements) -> None:
    base = base_config()
    for name in args.candidates:
        config = candidate_config(name, base, args)
        checks = evolved_checks(args, name)
        print(f"[robustness] {name}: {len(checks)} genotypes", flush=True)
        ref = reference_for(config)
        m.fill(executor, {c["key"]: tuple(c["sexprs"]) for c in checks}, {ref.name: ref})


# -- stage 3 ----------------------------------------------------------------------------


def build_population(args: argparse.Namespace) -> dict[str, tuple[str, str]]:
    path = args.out / "population.json"
    if path.exists():
        return {
            key_of(tuple(p["sexprs"])): tuple(p["sexprs"]) for p in json.loads(path.read_text())
        }
    rng = np.random.default_rng(args.seed)
    picked: list[dict[str, Any]] = [
        {"source": "reference serpenoid", "sexprs": REFERENCE_GAIT},
        {"source": "flat lateral wave", "sexprs": FLAT_WAVE},
    ]
    for name in args.candidates:
        exp = ExperimentDir.open(args.out / "evolve" / slug(name))
        for run in exp.store.finished_runs():
            last = run.last_generation or 0
            best = exp.store.individuals(run.key, last)[run.best_index or 0][1]
            picked.append({"source": f"{name} {run.key} best", "sexprs": _sexprs(best)})
            for phase, gen in (("early", 0), ("middle", last // 2), ("late", last)):
                inds = exp.store.individuals(run.key, gen)
                size = min(args.per_generation, len(inds))
                for i in rng.choice(len(inds), size=size, replace=False):
                    picked.append(
                        {"source": f"{name} {run.key} {phase}", "sexprs": _sexprs(inds[int(i)][1])}
                    )
    g_rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(args.seed)))
    for g in ramped_population(
        context_free_grammar(),
        g_rng,
        args.random_programs,
        from_mapping(ExperimentConfig, base_config()).gp,
    ):
        picked.append({"source": "random from G", "sexprs": g.sexprs()})
    unique: dict[str, dict[str, Any]] = {}
    for p in picked:
        unique.setdefault(key_of(p["sexprs"]), {"source": p["source"], "sexprs": list(p["sexprs"])})
    path.write_text(json.dumps(list(unique.values()), indent=1))
    return {k: tuple(v["sexprs"]) for k, v in unique.items()}


def population_settings(args: argparse.Namespace) -> dict[str, Fidelity]:
    """What evolution sees under every candidate (its first and its full fidelity), the
    references of both rolling models, and the cost-only settings. A setting equal to
    an earlier one is measured once, under the earlier name (``same_as``)."""
    base = base_config()
    wanted: list[Fidelity] = []
    for model in ("rows", "torque"):
        config = from_mapping(ExperimentConfig, merge(base, {"physics": {"rolling_model": model}}))
        wanted.append(reference_for(config))
    for name in args.candidates:
        config = candidate_config(name, base, args)
        wanted.append(dataclasses.replace(full_fidelity(config), name=f"{name} full"))
        screen = screen_fidelity(config)
        if screen is not None:
            wanted.append(dataclasses.replace(screen, name=f"{name} screen"))
    default = from_mapping(ExperimentConfig, base)
    for name, physics in EXTRA_SETTINGS.items():
        wanted.append(Fidelity(name, dataclasses.replace(default.physics, **physics)))
    out: dict[str, Fidelity] = {}
    for f in wanted:
        if not any(_same(f, g) for g in out.values()):
            out[f.name] = f
    return out


def same_as(setting: Fidelity, settings: dict[str, Fidelity]) -> Fidelity:
    return next(g for g in settings.values() if _same(setting, g))


def _same(a: Fidelity, b: Fidelity) -> bool:
    return (a.physics, a.headings_deg, a.aggregate) == (b.physics, b.headings_deg, b.aggregate)


def stage_population(args: argparse.Namespace, executor: Any, m: Measurements) -> None:
    population = build_population(args)
    print(f"[population] {len(population)} genotypes", flush=True)
    m.fill(executor, population, population_settings(args))
    # The noise floor: the next finer step against the reference, on a subset.
    base = base_config()
    keys = sorted(population)[:: max(1, len(population) // args.floor)][: args.floor]
    floors = {}
    for model in ("rows", "torque"):
        config = from_mapping(ExperimentConfig, merge(base, {"physics": {"rolling_model": model}}))
        floors[finer_for(config).name] = finer_for(config)
    m.fill(executor, {k: population[k] for k in keys}, floors)


# -- the report -------------------------------------------------------------------------


def agreement(candidate: list[float], reference: list[float]) -> dict[str, float]:
    c, r = np.asarray(candidate), np.asarray(reference)
    same = total = 0
    for i in range(len(r)):
        for j in range(i + 1, len(r)):
            if abs(r[i] - r[j]) > PAIR_MARGIN:
                total += 1
                same += (c[i] - c[j]) * (r[i] - r[j]) > 0
    top = max(1, len(r) // 10)
    overlap = len(set(np.argsort(-c)[:top]) & set(np.argsort(-r)[:top])) / top
    return {
        "pairs_agree": same / total if total else float("nan"),
        "pairs": total,
        "spearman": float(stats.spearmanr(c, r).statistic),
        "kendall": float(stats.kendalltau(c, r).statistic),
        "top10_overlap": overlap,
        "mean_abs_error": float(np.mean(np.abs(c - r))),
    }


def report(args: argparse.Namespace, m: Measurements) -> dict[str, Any]:
    base = base_config()
    population = build_population(args)
    settings = population_settings(args)
    keys = sorted(population)
    out: dict[str, Any] = {"population": len(keys), "candidates": {}, "settings": {}}

    def column(setting: Fidelity, ks: Iterable[str]) -> tuple[list[float], int, list[float]]:
        values, invalid, cpu = [], 0, []
        for k in ks:
            f, ok, c = m.fitness(k, setting)
            values.append(f)
            invalid += not ok
            cpu.append(c)
        return values, invalid, cpu

    for name, setting in settings.items():
        if any((k, name) not in m.data for k in keys):
            continue
        ref = settings[f"reference-{setting.physics.rolling_model}"]
        values, invalid, cpu = column(setting, keys)
        refs, _, _ = column(ref, keys)
        out["settings"][name] = {
            **setting.describe(),
            **agreement(values, refs),
            "invalid": invalid,
            "cpu_mean_s": float(np.mean(cpu)),
            "cpu_max_s": float(np.max(cpu)),
        }
    rows_ref = settings["reference-rows"]
    torque_ref = settings["reference-torque"]
    if all((k, s.name) in m.data for k in keys for s in (rows_ref, torque_ref)):
        out["models"] = agreement(column(torque_ref, keys)[0], column(rows_ref, keys)[0])
    out["noise_floor"] = {}
    for model in ("rows", "torque"):
        config = from_mapping(ExperimentConfig, merge(base, {"physics": {"rolling_model": model}}))
        finer, ref = finer_for(config), reference_for(config)
        ks = [k for k in keys if (k, finer.name) in m.data]
        if ks:
            out["noise_floor"][model] = {
                "genotypes": len(ks),
                **agreement(column(finer, ks)[0], column(ref, ks)[0]),
            }
    for name in args.candidates:
        out["candidates"][name] = candidate_summary(args, name, m, base)
    return out


def candidate_summary(
    args: argparse.Namespace, name: str, m: Measurements, base: dict[str, Any]
) -> dict[str, Any]:
    config = candidate_config(name, base, args)
    ref = reference_for(config)
    exp = ExperimentDir.open(args.out / "evolve" / slug(name))
    gens = [g for run in exp.store.runs() for g in exp.store.generations(run.key)]
    checks = evolved_checks(args, name)
    rows = []
    for c in checks:
        if (c["key"], ref.name) not in m.data:
            continue
        f, ok, _ = m.fitness(c["key"], ref)
        single = m.data[c["key"], ref.name][0]
        keep = f / c["recorded"] if c["recorded"] > 0 else float("nan")
        rows.append(
            {
                **{k: c[k] for k in ("run", "rank", "champion", "recorded", "fidelity")},
                "reference": f,
                "reference_heading0": single["fitness"],
                "keep": keep,
                "sexprs": c["sexprs"],
            }
        )
    champions = [r for r in rows if r["champion"]]
    top = [r for r in rows if r["rank"] < 10]
    requested = sum(g.requested for g in gens)
    simulated = sum(g.simulated for g in gens)
    cpu = sum(g.cpu_s for g in gens)
    confirmed = sum(g.extra.get("confirmed", 0) for g in gens)
    return {
        "what": CANDIDATES[name][2],
        "physics": CANDIDATES[name][0],
        "fidelity": CANDIDATES[name][1],
        "runs": len(champions),
        "champion_fitness": [r["recorded"] for r in champions],
        "champion_reference": [r["reference"] for r in champions],
        "champion_artefacts": sum(is_artefact(r["keep"]) for r in champions),
        "top10_artefacts": sum(is_artefact(r["keep"]) for r in top),
        "top10": len(top),
        "evolve_requested": requested,
        "evolve_simulated": simulated,
        "evolve_confirmed": confirmed,
        "evolve_cpu_s": cpu,
        "evolve_cpu_per_requested_s": cpu / requested if requested else None,
        "evolve_cpu_per_simulated_s": cpu / simulated if simulated else None,
        "checks": rows,
    }


def print_tables(data: dict[str, Any]) -> None:
    print(
        "\n| candidate | champions < 80% | top-10 < 80% | champion fitness -> reference |"
        " CPU s per simulated (evolve) |"
    )
    print("|---|---|---|---|---|")
    for name, c in data["candidates"].items():
        both = zip(c["champion_fitness"], c["champion_reference"], strict=True)
        pairs = ", ".join(f"{a:.0f}->{b:.0f}" for a, b in both)
        per = c["evolve_cpu_per_simulated_s"]
        print(
            f"| {name} | {c['champion_artefacts']}/{c['runs']} | {c['top10_artefacts']}/"
            f"{c['top10']} | {pairs} | {per:.3f} |"
        )
    print(
        "\n| setting | pairs agree | Spearman | Kendall | top-10% | MAE | invalid |"
        " CPU mean s | CPU max s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, s in data["settings"].items():
        print(
            f"| {name} | {s['pairs_agree']:.3f} | {s['spearman']:.3f} | {s['kendall']:.3f} | "
            f"{s['top10_overlap']:.2f} | {s['mean_abs_error']:.2f} | {s['invalid']} | "
            f"{s['cpu_mean_s']:.3f} | {s['cpu_max_s']:.2f} |"
        )
    for model, f in data.get("noise_floor", {}).items():
        print(
            f"noise floor {model} ({f['genotypes']}): pairs {f['pairs_agree']:.3f} "
            f"Spearman {f['spearman']:.3f} MAE {f['mean_abs_error']:.2f}"
        )
    if "models" in data:
        f = data["models"]
        print(
            f"torque vs rows reference: pairs {f['pairs_agree']:.3f} "
            f"Spearman {f['spearman']:.3f} MAE {f['mean_abs_error']:.2f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/fidelity-study"))
    parser.add_argument("--candidates", nargs="*", default=list(CANDIDATES))
    parser.add_argument("--runs", type=int, default=4)
    parser.add_argument("--population", type=int, default=60)
    parser.add_argument("--generations", type=int, default=10)
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--workers", type=int, default=0)
    parser.add_argument("--per-generation", type=int, default=1, dest="per_generation")
    parser.add_argument("--random-programs", type=int, default=40, dest="random_programs")
    parser.add_argument("--floor", type=int, default=40, help="genotypes in the noise floor")
    parser.add_argument("--stages", nargs="*", default=["evolve", "robustness", "population"])
    parser.add_argument("--report", action="store_true", help="only print the tables")
    parser.add_argument("--json", type=Path, help="write the study's figures here")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    m = Measurements(args.out / "measurements.jsonl")
    started = time.perf_counter()
    if not args.report:
        with make_executor(args.workers) as executor:
            if "evolve" in args.stages:
                stage_evolve(args, executor)
            if "robustness" in args.stages:
                stage_robustness(args, executor, m)
            if "population" in args.stages:
                stage_population(args, executor, m)
        print(f"stages done in {time.perf_counter() - started:.0f} s", flush=True)
    data = report(args, m)
    data["arguments"] = {k: (v.name if isinstance(v, Path) else v) for k, v in vars(args).items()}
    print_tables(data)
    if args.json:
        args.json.write_text(json.dumps(data, indent=1) + "\n")


if __name__ == "__main__":
    main()
