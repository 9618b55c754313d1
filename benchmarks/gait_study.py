"""The gait study of docs/physics.md: which readings of the paper make the Snakebot sidewind.

    python benchmarks/gait_study.py --out runs/gait-study                        # factorial
    python benchmarks/gait_study.py --out runs/gait-study --stages confirm       # candidates
    python benchmarks/gait_study.py --out runs/gait-study --report \\
        --json benchmarks/results/gait_study.json --figure docs/gait-study.png  # tables only

The paper is silent on the choices that decide whether evolution finds a rolling arc
or a sidewinding wave. Six of them are two-level factors (:data:`FACTORS`; the low
level is today's default, ``config_version: 4``), studied in a 2^(6-2) fractional
factorial design of resolution IV (:func:`design`: generators E = ABC, F = BCD, so
main effects are free of two-factor interactions, and the two-factor interactions
fall into seven alias chains, :data:`ALIAS_CHAINS`). Each of the 16 configurations
runs the paper's healthy protocol (``experiments/paper.yaml``: population 200, stop
at fitness 100, 30 generations, 16 without improvement) with ``--runs`` runs (4) from
one seed (:data:`STUDY_SEED`, never used before by the project).

Stages (each resumes where it stopped; data in --out):

1. ``evolve``: the 16 configurations.
2. ``champions``: every best-of-run measured (:func:`champion_measures`): its gait
   class, travelling wave, tracks and their angle (heading 0 at full fidelity); its
   fitness at the reference, at half the reference step and at four unseen headings
   (an artefact keeps < 80% of its recorded fitness); and its fitness at full fidelity
   on the body damaged at 1, 2, 4 and 8 evenly spread segments under each damage
   reading (limp, held, locked), for the generation-0 Fd/Fh of the champions.
3. ``confirm``: the candidates :func:`candidates` picks from the factorial, and
   today's default, at the paper's scale (10 runs, seed 2007), then their champions
   (``default``: today's default alone, the decisive run's healthy stage bit for bit).

The rule that picks a reading is declared in :func:`rule` and :func:`score` before
any of the study's runs was made (the history of this file shows it). Nothing about
the grammars G and G* enters it.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import itertools
import json
import math
import sqlite3
import time
from pathlib import Path
from typing import Any, Literal

from snakebot.analysis.tracks import contact_track_angle, contact_tracks
from snakebot.analysis.wave import travelling_wave
from snakebot.config import (
    ExperimentConfig,
    from_mapping,
    load_yaml,
    merge,
    with_version_defaults,
)
from snakebot.execution import make_executor
from snakebot.experiments.adapt import evenly_damaged
from snakebot.experiments.best_of_run import best_genotype
from snakebot.experiments.evolve import run_evolve
from snakebot.fidelity import (
    Fidelity,
    full_fidelity,
    is_artefact_of,
    reference_fidelity,
)
from snakebot.gp import Genotype, angle_tables, measure_genotype, recorded_trial
from snakebot.store.directory import ExperimentDir

ROOT = Path(__file__).resolve().parent.parent
#: The seed of the factorial's runs: one the project never used, the same for every
#: configuration (common random numbers: configurations differ by their readings).
STUDY_SEED = 31337
#: The seed of the paper-scale confirmations: the project's paper seed, so today's
#: default there is the decisive run's healthy stage, bit for bit.
PAPER_SEED = 2007
#: Runs per configuration of the factorial (the paper-scale confirmations run 10).
STUDY_RUNS = 4
DAMAGE_LEVELS = (1, 2, 4, 8)
DAMAGE_MODES: tuple[Literal["limp", "held", "locked"], ...] = ("limp", "held", "locked")

#: letter -> (factor, physics at the low level (today's), physics at the high level)
FACTORS: dict[str, tuple[str, dict[str, Any], dict[str, Any]]] = {
    "A": ("time unit", {"time_unit": "step"}, {"time_unit": "second"}),
    "B": ("saturation", {"angle_saturation": "clamp"}, {"angle_saturation": "tanh"}),
    "C": ("angle limit", {"angle_limit": math.pi / 4}, {"angle_limit": math.pi / 6}),
    "D": ("actuators", {"max_torque": 1.0}, {"max_torque": 0.5}),
    "E": ("rolling resistance", {"rolling_model": "torque"}, {"rolling_model": "none"}),
    "F": ("friction", {"friction_mu": 1.0}, {"friction_mu": 100.0}),
}
#: The level descriptions, for the tables.
LEVELS = {
    "A": ("control step", "seconds"),
    "B": ("clamp", "limit x tanh(x / limit)"),
    "C": ("pi/4", "pi/6"),
    "D": ("1 N m", "0.5 N m"),
    "E": ("torque, rho 0.01", "none"),
    "F": ("mu 1", "mu 100 (ODE demos' dInfinity)"),
}
#: The two-factor interactions of the design, by alias chain (I = ABCE = BCDF = ADEF).
ALIAS_CHAINS = ("AB=CE", "AC=BE", "AD=EF", "AE=BC=DF", "AF=DE", "BD=CF", "BF=CD")


def design() -> list[dict[str, int]]:
    """The 16 runs of the 2^(6-2) design: A..D in standard order, E = ABC, F = BCD."""
    rows = []
    for d, c, b, a in itertools.product((-1, 1), repeat=4):
        rows.append({"A": a, "B": b, "C": c, "D": d, "E": a * b * c, "F": b * c * d})
    return rows


def config_name(levels: dict[str, int]) -> str:
    """``c-`` and the letters at their high level (``c-`` alone: today's default)."""
    return "c-" + "".join(k for k in FACTORS if levels[k] > 0)


def physics_of(levels: dict[str, int]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for letter, (_name, low, high) in FACTORS.items():
        out.update(high if levels[letter] > 0 else low)
    return out


def experiment_config(
    physics: dict[str, Any], runs: int, seed: int, args: argparse.Namespace, name: str
) -> ExperimentConfig:
    """The paper's healthy protocol of config_version 4 with ``physics`` changed (and,
    for a smoke check of this script only, ``--population`` and ``--generations``)."""
    base = load_yaml(ROOT / "experiments" / "paper.yaml")
    evolution = {
        k: v
        for k, v in (("population", args.population), ("max_generations", args.generations))
        if v
    }
    data = merge(
        base,
        {
            "name": f"gait-{name}",
            "seed": seed,
            "runs": runs,
            "workers": args.workers,
            "config_version": 4,
            "physics": physics,
            "evolution": evolution,
        },
    )
    config = from_mapping(ExperimentConfig, with_version_defaults(data))
    config.validate()
    return config


# -- the measures of a champion -----------------------------------------------------------


def checks(config: ExperimentConfig) -> dict[str, Fidelity]:
    """The robustness checks of a champion (as benchmarks/champion_check.py names them)."""
    reference = reference_fidelity(config.physics)
    unseen = tuple(h + 11.25 for h in reference.headings_deg)
    return {
        "reference": reference,
        "finer": reference_fidelity(config.physics, dt_s=0.000625),
        "other headings": dataclasses.replace(reference, headings_deg=unseen),
    }


def _fitness_task(item: tuple[str, Fidelity, tuple[int, ...]]) -> float:
    xml, fidelity, damaged = item
    return measure_genotype(fidelity, Genotype.from_xml(xml), damaged).fitness


def _gait_task(item: tuple[str, Fidelity]) -> dict[str, Any]:
    xml, fidelity = item
    pitch, yaw = angle_tables(Genotype.from_xml(xml), fidelity.physics)
    trial = recorded_trial(fidelity, pitch, yaw)
    traj, contacts = trial.recording.trajectory, trial.recording.ground_contacts
    angle = contact_track_angle(traj, contacts)
    return {
        "gait": trial.gait,
        "fitness_full": trial.result.fitness,
        "direction_deg": trial.result.direction_deg,
        "tracks": len(contact_tracks(traj, contacts)),
        "track_angle_deg": angle if math.isfinite(angle) else None,
        "wave": travelling_wave(pitch, yaw).as_dict(),
    }


def damaged_fidelities(config: ExperimentConfig) -> dict[str, tuple[Fidelity, tuple[int, ...]]]:
    """``MODE/LEVEL`` -> (full fidelity under that damage reading, damaged segments)."""
    full = full_fidelity(config)
    out = {}
    for mode in DAMAGE_MODES:
        physics = dataclasses.replace(config.physics, damage_mode=mode)
        fidelity = dataclasses.replace(full, physics=physics)
        for level in DAMAGE_LEVELS:
            out[f"{mode}/{level}"] = (fidelity, evenly_damaged(level, physics))
    return out


def champion_measures(
    config: ExperimentConfig, champions: list[tuple[str, float, str]], executor: Any
) -> list[dict[str, Any]]:
    """Every measure of every champion (run key, recorded fitness, genotype XML)."""
    named = checks(config)
    damaged = damaged_fidelities(config)
    fitness_tasks: list[tuple[str, Fidelity, tuple[int, ...]]] = []
    for _key, _recorded, xml in champions:
        fitness_tasks += [(xml, f, ()) for f in named.values()]
        fitness_tasks += [(xml, f, segments) for f, segments in damaged.values()]
    values = executor.map(_fitness_task, fitness_tasks)
    gaits = executor.map(_gait_task, [(xml, full_fidelity(config)) for *_x, xml in champions])
    per = len(named) + len(damaged)
    rows = []
    for i, (key, recorded, xml) in enumerate(champions):
        mine = values[i * per : (i + 1) * per]
        row: dict[str, Any] = {"run": key, "recorded": recorded, "genotype_xml": xml}
        row.update(dict(zip(named, mine[: len(named)], strict=True)))
        row["damaged"] = dict(zip(damaged, mine[len(named) :], strict=True))
        row.update(gaits[i])
        rows.append(row)
    return rows


# -- stages -------------------------------------------------------------------------------


def _runs_done(out: Path, runs: int) -> bool:
    if not (out / "store.sqlite").exists():
        return False
    return len(query(out, "SELECT run_key FROM runs WHERE status = 'finished'")) == runs


def query(out: Path, sql: str) -> list[dict[str, Any]]:
    """Rows of an experiment's store, read-only."""
    path = out / "store.sqlite"
    with contextlib.closing(sqlite3.connect(f"file:{path}?mode=ro", uri=True)) as db:
        db.row_factory = sqlite3.Row
        return [dict(r) for r in db.execute(sql)]


def evolve_and_measure(
    config: ExperimentConfig, out: Path, executor: Any, args: argparse.Namespace
) -> None:
    """Evolve ``config`` into ``out`` (resuming), then measure its champions once;
    nothing if it was measured in an earlier session whose runs/ is gone (its kept
    summary, :func:`keep`)."""
    kept = kept_path(out, args)
    if kept is not None and kept.exists() and not (out / "store.sqlite").exists():
        return
    if not _runs_done(out, config.runs):
        started = time.perf_counter()
        print(f"[evolve] {out.name}", flush=True)
        run_evolve(config, out, executor, resume=(out / "store.sqlite").exists()).close()
        print(f"[evolve] {out.name} done in {time.perf_counter() - started:.0f} s", flush=True)
    path = out / "champions.json"
    if path.exists():
        return
    with ExperimentDir.open(out) as exp:
        champions = [
            (r.key, float(r.best_fitness or 0), best_genotype(exp, r).to_xml())
            for r in exp.store.finished_runs()
        ]
    started = time.perf_counter()
    rows = champion_measures(config, champions, executor)
    print(f"[champions] {out.name} in {time.perf_counter() - started:.0f} s", flush=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(rows, indent=1) + "\n")
    tmp.replace(path)


def factorial_dir(args: argparse.Namespace, levels: dict[str, int]) -> Path:
    return args.out / "factorial" / config_name(levels)


def stage_factorial(args: argparse.Namespace, executor: Any) -> None:
    for levels in design():
        name = config_name(levels)
        if args.configs and name not in args.configs:
            continue
        config = experiment_config(physics_of(levels), args.runs, STUDY_SEED, args, name)
        evolve_and_measure(config, factorial_dir(args, levels), executor, args)


TODAY = {k: -1 for k in FACTORS}


def stage_default(args: argparse.Namespace, executor: Any) -> None:
    """Today's default at the paper's scale: the decisive run's healthy stage, bit for
    bit (its seed, its config_version), measured as the candidates are."""
    config = experiment_config(physics_of(TODAY), 10, PAPER_SEED, args, config_name(TODAY))
    evolve_and_measure(config, args.out / "confirm" / config_name(TODAY), executor, args)


def stage_confirm(args: argparse.Namespace, executor: Any) -> None:
    summaries = [summarise(factorial_dir(args, lv), lv, args) for lv in design()]
    for levels in [TODAY, *candidates(summaries)]:
        name = config_name(levels)
        config = experiment_config(physics_of(levels), 10, PAPER_SEED, args, name)
        evolve_and_measure(config, args.out / "confirm" / name, executor, args)


# -- summaries, the rule and the candidates -----------------------------------------------


def cost(out: Path) -> dict[str, float]:
    """Core-seconds of every trial the runs made, per requested evaluation."""
    gens = query(out, "SELECT requested FROM generations")
    trials = query(out, "SELECT cpu_s FROM trials")
    requested = sum(g["requested"] for g in gens)
    core_s = math.fsum(t["cpu_s"] for t in trials)
    return {"requested": requested, "core_s": core_s, "core_s_per_requested": core_s / requested}


#: Where ``--keep`` puts each measured configuration's summary and champions, committed
#: so that a session whose runs/ is gone need not evolve them again (the runs are
#: deterministic: evolving them again gives the same).
KEPT = ROOT / "benchmarks" / "results" / "gait_study"


def kept_path(out: Path, args: argparse.Namespace) -> Path | None:
    """``KEPT/factorial/c-AE.json`` for ``OUT/factorial/c-AE``; None when ``args`` asks
    for another scale than the study's (``--runs``, ``--population``,
    ``--generations``): the kept results are the study's and stand for nothing else."""
    if args.runs != STUDY_RUNS or args.population is not None or args.generations is not None:
        return None
    return KEPT / out.parent.name / f"{out.name}.json"


def summarise(out: Path, levels: dict[str, int], args: argparse.Namespace) -> dict[str, Any]:
    """One configuration's responses, from its directory or, without one, from its kept
    summary (``measured`` False for a configuration not measured yet)."""
    if (out / "champions.json").exists():
        return _summarise_store(out, levels)
    kept = kept_path(out, args)
    if kept is not None and kept.exists():
        summary: dict[str, Any] = json.loads(kept.read_text())["summary"]
        return summary
    return {"name": config_name(levels), "levels": levels, "measured": False}


def keep(out: Path, levels: dict[str, int], args: argparse.Namespace) -> None:
    """Write a measured configuration's summary and champions under :data:`KEPT` (at the
    study's scale only: a smoke check never overwrites the study's results)."""
    kept = kept_path(out, args)
    if kept is None or not (out / "champions.json").exists():
        return
    data = {
        "summary": _summarise_store(out, levels),
        "champions": json.loads((out / "champions.json").read_text()),
    }
    kept.parent.mkdir(parents=True, exist_ok=True)
    kept.write_text(json.dumps(data, indent=1) + "\n")


def _summarise_store(out: Path, levels: dict[str, int]) -> dict[str, Any]:
    rows = json.loads((out / "champions.json").read_text())
    # a store of schema 3 and before names the last generation index 'generations'
    runs = {
        r["run_key"]: {**r, "last_generation": r.get("last_generation", r.get("generations"))}
        for r in query(out, "SELECT * FROM runs")
    }
    n = len(rows)
    passed = [
        runs[r["run"]] for r in rows if str(runs[r["run"]]["termination"]).startswith("fitness >")
    ]
    fh = max(r["fitness_full"] for r in rows)
    fd_fh = {
        mode: {
            str(level): max(r["damaged"][f"{mode}/{level}"] for r in rows) / fh
            for level in DAMAGE_LEVELS
        }
        for mode in DAMAGE_MODES
    }
    artefacts = {
        k: sum(is_artefact_of(r[k], r["recorded"]) for r in rows)
        for k in ("reference", "finer", "other headings")
    }
    any_artefact = sum(any(is_artefact_of(r[k], r["recorded"]) for k in artefacts) for r in rows)
    angles = [r["track_angle_deg"] for r in rows if r["track_angle_deg"] is not None]
    return {
        "name": config_name(levels),
        "levels": levels,
        "measured": True,
        "runs": n,
        "passed_target": len(passed),
        "generations_to_target": (
            sum(p["last_generation"] for p in passed) / len(passed) if passed else None
        ),
        "sidewinding": sum(r["gait"] == "sidewinding" for r in rows),
        "travelling_wave": sum(bool(r["wave"]["travelling"]) for r in rows),
        "gaits": {g: sum(r["gait"] == g for r in rows) for g in sorted({r["gait"] for r in rows})},
        "mean_tracks": sum(r["tracks"] for r in rows) / n,
        "mean_track_angle_deg": sum(angles) / len(angles) if angles else None,
        "median_recorded": sorted(r["recorded"] for r in rows)[n // 2],
        "fh": fh,
        "generation0_fd_fh": fd_fh,
        "artefacts": artefacts,
        "any_artefact": any_artefact,
        **cost(out),
    }


def damage_mode_hurting(summary: dict[str, Any]) -> str | None:
    """The damage reading under which the champions' generation-0 Fd/Fh is below 1 at
    every level: today's (limp) if it qualifies, else the qualifying one with the lowest
    mean Fd/Fh; None if none does. Part of the declared rule."""
    ok = [m for m in DAMAGE_MODES if all(v < 1 for v in summary["generation0_fd_fh"][m].values())]
    if not ok:
        return None
    if "limp" in ok:
        return "limp"
    return min(ok, key=lambda m: sum(summary["generation0_fd_fh"][m].values()))


def rule(summary: dict[str, Any]) -> dict[str, bool]:
    """The declared rule at the paper's scale (10 runs), criterion by criterion:
    (i) at least 7 of 10 champions sidewind by their tracks; (ii) under some damage
    reading the champions' generation-0 Fd/Fh is below 1 at every level; (iii) at most
    1 of 10 champions keeps less than 80% at the reference and at most 2 of 10 at half
    the step or at unseen headings; (iv) at least 8 of 10 runs pass fitness 100 within
    30 generations. A reading is adopted if it meets all four; among several, the one
    with the lowest core-seconds per requested evaluation."""
    n = summary["runs"]
    a = summary["artefacts"]
    return {
        "i_sidewinding": summary["sidewinding"] >= 0.7 * n,
        "ii_damage_hurts": damage_mode_hurting(summary) is not None,
        "iii_robust": a["reference"] <= 0.1 * n
        and a["finer"] <= 0.2 * n
        and a["other headings"] <= 0.2 * n,
        "iv_passes": summary["passed_target"] >= 0.8 * n,
    }


def score(summary: dict[str, Any]) -> float:
    """The declared closeness to the rule, in [0, 4]: the share of champions that
    sidewind, the share of damage levels at which generation-0 Fd/Fh is below 1 (under
    the damage reading with most such levels), the share of champions that are no
    artefact in any check, the share of runs passing the target. It ranks the
    factorial's configurations for confirmation and, if no reading meets (i) and (ii),
    names the closest."""
    n = summary["runs"]
    below = max(sum(v < 1 for v in summary["generation0_fd_fh"][m].values()) for m in DAMAGE_MODES)
    return (
        summary["sidewinding"] / n
        + below / len(DAMAGE_LEVELS)
        + 1
        - summary["any_artefact"] / n
        + summary["passed_target"] / n
    )


def main_effects(summaries: list[dict[str, Any]], response: Any) -> dict[str, float]:
    """Main effects (mean at the high level minus mean at the low one) and the
    two-factor interaction chains of ``response(summary)``, over the design."""
    values = [(s["levels"], float(response(s))) for s in summaries]
    half = len(values) / 2
    out = {}
    for letter in FACTORS:
        out[letter] = sum(lv[letter] * v for lv, v in values) / half
    for chain in ALIAS_CHAINS:
        a, b = chain[0], chain[1]
        out[chain] = sum(lv[a] * lv[b] * v for lv, v in values) / half
    return out


def candidates(summaries: list[dict[str, Any]]) -> list[dict[str, int]]:
    """The readings confirmed at the paper's scale: the two configurations of the
    factorial with the highest :func:`score` (ties: the cheaper), and the combination
    the main effects on the score predict best (each factor at the level its main
    effect favours, today's where the effect is 0) when it is not one of those two;
    else the third by score."""
    ranked = sorted(summaries, key=lambda s: (-score(s), s["core_s_per_requested"]))
    chosen = [ranked[0]["levels"], ranked[1]["levels"]]
    effects = main_effects(summaries, score)
    predicted = {k: (1 if effects[k] > 0 else -1) for k in FACTORS}
    chosen.append(predicted if predicted not in chosen else ranked[2]["levels"])
    return chosen


def adopted(confirmed: list[dict[str, Any]]) -> dict[str, Any]:
    """The declared choice among the paper-scale confirmations: the cheapest reading
    meeting all four criteria; else, if none meets (i) and (ii), the closest by
    :func:`score` is named and today's default kept."""
    meeting = [s for s in confirmed if all(rule(s).values())]
    if meeting:
        best = min(meeting, key=lambda s: s["core_s_per_requested"])
        return {
            "adopted": best["name"],
            "damage_mode": damage_mode_hurting(best),
            "why": "meets (i)-(iv); the cheapest of those that do",
        }
    closest = max(confirmed, key=score)
    both = [s["name"] for s in confirmed if rule(s)["i_sidewinding"] and rule(s)["ii_damage_hurts"]]
    why = (
        "none meets (i) and (ii)"
        if not both
        else f"{', '.join(both)} meet (i) and (ii) but not (iii) or (iv)"
    )
    return {
        "adopted": None,
        "closest": closest["name"],
        "closest_score": score(closest),
        "why": f"{why}: today's default is kept",
    }


# -- report -------------------------------------------------------------------------------

RESPONSES: dict[str, Any] = {
    "passed target (of runs)": lambda s: s["passed_target"] / s["runs"],
    "sidewinding (share)": lambda s: s["sidewinding"] / s["runs"],
    "travelling wave (share)": lambda s: s["travelling_wave"] / s["runs"],
    "tracks (mean)": lambda s: s["mean_tracks"],
    "artefact, any check (share)": lambda s: s["any_artefact"] / s["runs"],
    "gen-0 Fd/Fh at 1, limp": lambda s: s["generation0_fd_fh"]["limp"]["1"],
    "gen-0 Fd/Fh at 1, locked": lambda s: s["generation0_fd_fh"]["locked"]["1"],
    "gen-0 Fd/Fh at 8, limp": lambda s: s["generation0_fd_fh"]["limp"]["8"],
    "core-s per evaluation": lambda s: s["core_s_per_requested"],
    "score": score,
}


def report(args: argparse.Namespace) -> dict[str, Any]:
    summaries = [summarise(factorial_dir(args, lv), lv, args) for lv in design()]
    done = [s for s in summaries if s["measured"]]
    data: dict[str, Any] = {
        "factors": {
            k: {
                "name": v[0],
                "low": LEVELS[k][0],
                "high": LEVELS[k][1],
                "physics_low": v[1],
                "physics_high": v[2],
            }
            for k, v in FACTORS.items()
        },
        "design": "2^(6-2), resolution IV, E = ABC, F = BCD",
        "seed": STUDY_SEED,
        "runs_per_configuration": args.runs,
        "population": args.population or "the paper's (200)",
        "max_generations": args.generations or "the paper's (30)",
        "configurations": summaries,
    }
    for s in done:
        s["score"] = score(s)
        s["rule"] = rule(s)
        s["damage_mode_hurting"] = damage_mode_hurting(s)
    if len(done) == len(summaries):
        data["effects"] = {name: main_effects(done, f) for name, f in RESPONSES.items()}
        data["candidates"] = [config_name(lv) for lv in candidates(done)]
        confirmed = []
        for levels in [TODAY, *candidates(done)]:
            s = summarise(args.out / "confirm" / config_name(levels), levels, args)
            if s["measured"]:
                s["score"], s["rule"] = score(s), rule(s)
                s["damage_mode_hurting"] = damage_mode_hurting(s)
            confirmed.append(s)
        data["confirmed"] = confirmed
        if all(s["measured"] for s in confirmed):
            data["choice"] = adopted(confirmed)
    return data


def print_tables(data: dict[str, Any]) -> None:
    print(
        "| config | pass 100 | gens | sidewind | wave | tracks | artefacts ref/finer/head "
        "| Fd/Fh gen 0 limp 1,2,4,8 | locked | held | core-s/eval | score |"
    )
    print("|---" * 12 + "|")
    for s in data["configurations"] + data.get("confirmed", []):
        if not s["measured"]:
            print(f"| {s['name']} | (not measured) |")
            continue
        a = s["artefacts"]
        fd = {
            m: ", ".join(f"{v:.2f}" for v in s["generation0_fd_fh"][m].values())
            for m in DAMAGE_MODES
        }
        gens = s["generations_to_target"]
        print(
            f"| {s['name']} | {s['passed_target']}/{s['runs']} | "
            f"{'-' if gens is None else f'{gens:.1f}'} | {s['sidewinding']} | "
            f"{s['travelling_wave']} | {s['mean_tracks']:.1f} | "
            f"{a['reference']}/{a['finer']}/{a['other headings']} | {fd['limp']} | "
            f"{fd['locked']} | {fd['held']} | {s['core_s_per_requested']:.3f} | "
            f"{s['score']:.2f} |"
        )
    for name, effects in data.get("effects", {}).items():
        cells = ", ".join(f"{k} {v:+.3g}" for k, v in effects.items())
        print(f"{name}: {cells}")
    if "candidates" in data:
        print("candidates:", ", ".join(data["candidates"]))
    if "choice" in data:
        print("choice:", data["choice"])


FIGURE_RESPONSES = (
    "passed target (of runs)",
    "sidewinding (share)",
    "travelling wave (share)",
    "artefact, any check (share)",
    "gen-0 Fd/Fh at 1, limp",
    "core-s per evaluation",
)


def effects_figure(data: dict[str, Any], path: Path) -> None:
    """Main effects and interaction chains of the main responses, one panel each, and,
    once the confirmation stage is measured, a bottom row with the paper-scale
    confirmations: their generation-0 Fd/Fh per damage level and reading, and their
    counts on the rule's criteria."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    effects = data["effects"]
    confirmed = [s for s in data.get("confirmed", []) if s.get("measured")]
    rows = 3 if confirmed else 2
    fig, axes = plt.subplots(rows, 3, figsize=(13, 3.6 * rows), constrained_layout=True)
    for ax, name in zip(axes.flat, FIGURE_RESPONSES, strict=False):
        terms = list(effects[name])
        values = [effects[name][t] for t in terms]
        colours = ["tab:blue" if len(t) == 1 else "tab:grey" for t in terms]
        ax.bar(range(len(terms)), values, color=colours)
        ax.axhline(0, color="black", linewidth=0.6)
        ax.set_xticks(range(len(terms)))
        ax.set_xticklabels(terms, rotation=60, fontsize=8)
        ax.set_title(name, fontsize=10)
        if not any(values):  # a response that never varied: say so, not an empty box
            ax.text(
                0.5,
                0.5,
                "the same in every configuration:\nevery effect is 0",
                ha="center",
                va="center",
                transform=ax.transAxes,
                fontsize=9,
            )
    if confirmed:
        _confirmation_panels(axes[2], confirmed)
    names = [f"{k} {v['name']}: {v['low']} -> {v['high']}" for k, v in data["factors"].items()]
    fig.suptitle(
        f"Gait study, 2^(6-2) design, {data['runs_per_configuration']} runs per configuration: "
        "effect of each factor's high level (blue: main effects; grey: two-factor chains)\n"
        + "; ".join(names[:3])
        + "\n"
        + "; ".join(names[3:]),
        fontsize=9,
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _label(summary: dict[str, Any]) -> str:
    """A configuration's name for a legend ("c-" is today's default)."""
    return "c- (today's)" if summary["name"] == "c-" else str(summary["name"])


def _confirmation_panels(axes: Any, confirmed: list[dict[str, Any]]) -> None:
    """The bottom row: generation-0 Fd/Fh of the confirmed readings under a limp and a
    locked joint (below 1: damage costs velocity, as in the paper), and their counts on
    the rule's criteria."""
    for ax, mode in zip(axes[:2], ("limp", "locked"), strict=True):
        for s in confirmed:
            values = [s["generation0_fd_fh"][mode][str(n)] for n in DAMAGE_LEVELS]
            ax.plot(range(len(DAMAGE_LEVELS)), values, marker="o", label=_label(s))
        ax.axhline(1, color="black", linewidth=0.6)
        ax.set_xticks(range(len(DAMAGE_LEVELS)))
        ax.set_xticklabels([str(n) for n in DAMAGE_LEVELS])
        ax.set_xlabel("damaged segments", fontsize=9)
        ax.set_title(f"paper scale (10 runs): generation-0 Fd/Fh, {mode} joint", fontsize=10)
        ax.legend(fontsize=8)
    ax = axes[2]
    criteria = {
        "sidewind\n(i: >= 7)": lambda s: s["sidewinding"],
        "pass 100\n(iv: >= 8)": lambda s: s["passed_target"],
        "artefact at\nreference (iii: <= 1)": lambda s: s["artefacts"]["reference"],
        "travelling\nwave": lambda s: s["travelling_wave"],
    }
    width = 0.8 / len(confirmed)
    for i, s in enumerate(confirmed):
        xs = [j + (i - (len(confirmed) - 1) / 2) * width for j in range(len(criteria))]
        ax.bar(xs, [f(s) for f in criteria.values()], width=width, label=_label(s))
    ax.set_xticks(range(len(criteria)))
    ax.set_xticklabels(list(criteria), fontsize=8)
    ax.set_ylim(0, 10.5)
    ax.set_ylabel("champions or runs, of 10", fontsize=9)
    ax.set_title("paper scale: the rule's criteria", fontsize=10)
    ax.legend(fontsize=8)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/gait-study"))
    parser.add_argument(
        "--stages", nargs="*", default=["factorial"], choices=["factorial", "default", "confirm"]
    )
    parser.add_argument("--runs", type=int, default=STUDY_RUNS, help="runs per configuration")
    parser.add_argument("--workers", type=int, default=0)
    parser.add_argument("--configs", nargs="*", help="only these configurations (c-, c-AE, ...)")
    parser.add_argument("--population", type=int, help="smoke checks of this script only")
    parser.add_argument("--generations", type=int, help="smoke checks of this script only")
    parser.add_argument("--report", action="store_true", help="only print the tables")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--figure", type=Path, help="the effects figure (PNG)")
    parser.add_argument(
        "--keep", action="store_true", help=f"write every measured summary under {KEPT}"
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    if not args.report:
        with make_executor(args.workers) as executor:
            for stage in args.stages:
                stages = {
                    "factorial": stage_factorial,
                    "default": stage_default,
                    "confirm": stage_confirm,
                }
                stages[stage](args, executor)
    if args.keep:
        for levels in design():
            keep(factorial_dir(args, levels), levels, args)
        for kind in ("confirm",):
            for out in sorted((args.out / kind).glob("c-*")):
                keep(out, {k: (1 if k in out.name[2:] else -1) for k in FACTORS}, args)
    data = report(args)
    print_tables(data)
    if args.json:
        args.json.write_text(json.dumps(data, indent=1) + "\n")
    if args.figure and "effects" in data:
        effects_figure(data, args.figure)


if __name__ == "__main__":
    main()
