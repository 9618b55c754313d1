"""What the grammar changed in an adaptation sweep's populations, from its store alone.

Per damage level and arm (G, G*, G*+), over the finished runs:

(a) ``likelihood``: for the rule choices of the grammar-made individuals of
    generation 0 (origin ``init``, both trees whole) and of every mutation (the
    subtree it derived, at its recorded mutation point), ``log P_G*(choice) -
    log P_G(choice)`` (:mod:`snakebot.gp.likelihood`; in a run of a grammar that
    learns, such as G*+, P_G* is its table as it was when the choice was made): the
    number of choices,
    the mean over those G* allows, the share above log 2 (G* at least twice as
    likely as G) and the share G* forbids (probability 0 under G*);
(b) ``generation0``: the fitness on the damaged body (as Fd/Fh) of the
    champions and of the grammar-made individuals, and the share of those that
    beat the best champion; all at one fidelity (``fidelity``): the screen's,
    which measured every new individual, when the sweep screens (a generation's
    recorded fitnesses mix the screen's and the full one's: docs/physics.md);
(c) ``ancestry``: the share of each final best's pedigree that goes back to
    champions and to grammar-made individuals of generation 0 (each parent
    of a crossover child counts half, the one parent of a copy, elite or
    mutation all of it; the shares of a run sum to 1); the operator that made
    the final best where it first appeared (following elites and copies back);
    and the operator of every new best (a generation whose best beats every
    earlier one: ``champion`` or ``init`` in generation 0, then ``crossover``,
    ``mutation`` of a copy, or ``crossover+mutation``); and the number of
    mutations on the final best's main line (it, its main parent, ... back to
    generation 0), i.e. how many grammar-derived subtrees it went through;
(d) ``diversity``: the mean over runs of each generation's share of distinct
    genotypes;

and ``usage``: the grammar's recorded choices and fallbacks (generation 0 and
the mutations after it).

Every arm is served alike: a run's grammar is its arm's
(:func:`~snakebot.experiments.adapt.arm_grammar`), and one that learns (a
:class:`~snakebot.grammar.cfg.LearningGrammar`, as G*+) is brought generation by
generation to the state each generation varied with by :meth:`replay_all` of the
updates its records hold, as a resumed run is. A grammar that also says how far
it moved (:class:`Drifting`, as G*+ from G*:
:meth:`~snakebot.grammar.online.OnlineGrammar.drift`) gets ``online``: that after
each generation, each number the mean over runs.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from snakebot.experiments.adapt import arm_grammar, snapshot_meta
from snakebot.experiments.grammars import experiment_rules
from snakebot.gp import Genotype
from snakebot.gp.likelihood import choice_log_ratios
from snakebot.grammar import EXPRESSIONS, ContextFreeGrammar, Grammar
from snakebot.grammar.cfg import LearningGrammar
from snakebot.grammar.files import from_dict
from snakebot.records import GenerationRecord, IndividualRecord
from snakebot.report.tables import Column, Table
from snakebot.store.directory import ExperimentDir

FOUNDERS = ("champion", "init")  # the origins of generation 0
LOG2 = math.log(2.0)


@runtime_checkable
class Drifting(Protocol):
    """A grammar that says how far it moved from where it started: numbers by name
    (G*+: ``contexts``, ``moved``, ``mean_tv``, ``max_tv``, and ``updates``)."""

    def drift(self) -> Mapping[str, float | int]:
        """How far the grammar moved from where it started, numbers by name."""


def operator_of(origin: str, parents: Sequence[int]) -> str:
    """The operator that made an individual: its origin, a mutation of a crossover
    child (two parents) told from one of a copy."""
    if origin == "mutation" and len(parents) == 2:
        return "crossover+mutation"
    return origin


def founder_shares(
    generations: Sequence[Sequence[IndividualRecord]], index: int
) -> dict[str, float]:
    """The share of the pedigree of individual ``index`` of the last generation that
    goes back to each origin of generation 0 (``champion``, ``init``): a child of two
    parents takes half from each, of one parent all. The shares sum to 1."""
    memo: dict[tuple[int, int], dict[str, float]] = {}
    for g, population in enumerate(generations):  # bottom-up: no deep recursion
        for rec in population:
            if g == 0 or not rec.parents:
                memo[(g, rec.idx)] = {rec.origin if g == 0 else "unknown": 1.0}
                continue
            share: dict[str, float] = {}
            weight = 1.0 / len(rec.parents)
            for p in rec.parents:
                for origin, value in memo[(g - 1, p)].items():
                    share[origin] = share.get(origin, 0.0) + weight * value
            memo[(g, rec.idx)] = share
    return memo[(len(generations) - 1, index)]


def first_appearance(generations: Sequence[Sequence[IndividualRecord]], index: int) -> str:
    """The operator that made individual ``index`` of the last generation, following
    its elite and copy ancestors back to where the genotype was made."""
    g = len(generations) - 1
    rec = generations[g][index]
    while rec.origin in ("elite", "copy") and g > 0:
        g -= 1
        rec = generations[g][rec.parents[0]]
    return operator_of(rec.origin, rec.parents)


def main_line(generations: Sequence[Sequence[IndividualRecord]], index: int) -> Counter[str]:
    """The operators along the main line of individual ``index`` of the last generation:
    it, its main parent, that one's main parent, ... back to generation 0 (elites and
    copies included), counted: how often a crossover or a mutation changed it."""
    ops: Counter[str] = Counter()
    g, rec = len(generations) - 1, generations[-1][index]
    while g > 0 and rec.parents:
        ops[operator_of(rec.origin, rec.parents)] += 1
        g, rec = g - 1, generations[g - 1][rec.parents[0]]
    ops[rec.origin] += 1
    return ops


def new_best_operators(
    generations: Sequence[Sequence[IndividualRecord]], bests: Sequence[float] | None = None
) -> list[str]:
    """The operator of the individual that set each new best (generation 0's best,
    then every generation whose best beats all before it). ``bests``: each
    generation's recorded best (default: its highest fitness); the individual is
    the first with that fitness, one measured at full fidelity first (a screened
    fitness can exceed the best when a confirmation stopped it early)."""
    out: list[str] = []
    best = -math.inf
    for g, population in enumerate(generations):
        value = bests[g] if bests is not None else max(r.fitness for r in population)
        if value > best:
            best = value
            holders = [r for r in population if r.fitness == value] or list(population)
            top = min(holders, key=lambda r: (r.fidelity != "full", -r.fitness, r.idx))
            out.append(operator_of(top.origin, top.parents))
    return out


def log_ratio_summary(values: Iterable[float]) -> dict[str, Any]:
    """Choices, the mean log ratio over those G* allows, the share above log 2 and the
    share G* forbids (-inf)."""
    arr = np.asarray(list(values), dtype=np.float64)
    finite = arr[np.isfinite(arr)]
    n = int(arr.size)
    return {
        "choices": n,
        "mean": float(finite.mean()) if finite.size else math.nan,
        "share_above_log2": float((arr > LOG2).sum() / n) if n else math.nan,
        "share_forbidden": float((arr == -math.inf).sum() / n) if n else math.nan,
    }


def individual_log_ratios(
    rec: IndividualRecord, generation: int, gstar: Grammar, g: Grammar
) -> tuple[str, list[float]] | None:
    """(``init`` or ``mutation``, the log ratios of the choices the grammar made for
    this individual), or None for one the grammar did not make."""
    if generation == 0 and rec.origin == "init":
        genotype = Genotype.from_xml(rec.genotype_xml, g.rules)
        ratios = [r for e in EXPRESSIONS for r in choice_log_ratios(genotype.tree(e), e, gstar, g)]
        return "init", ratios
    if rec.origin == "mutation" and rec.mutated is not None:
        expression, node = rec.mutated
        genotype = Genotype.from_xml(rec.genotype_xml, g.rules)
        return "mutation", choice_log_ratios(genotype.tree(expression), expression, gstar, g, node)
    return None


def mechanism(exp: ExperimentDir) -> dict[int, dict[str, dict[str, Any]]]:
    """damage level -> arm -> the diagnostics (a)-(d) and the grammar's usage."""
    fh = float(exp.store.meta("fh") or "nan")
    grammar_json = snapshot_meta(exp.store).get("gstar")
    if not grammar_json:
        return {}
    g = ContextFreeGrammar(experiment_rules(exp))
    gstar = from_dict(json.loads(grammar_json), g.rules, label="the sweep's copy of G*")
    adaptation = exp.config().adaptation
    acc: dict[int, dict[str, dict[str, Any]]] = {}
    for run in exp.store.finished_runs():
        arm = acc.setdefault(len(run.damaged), {}).setdefault(run.arm, _empty())
        records = exp.store.generations(run.key)
        made_for_run = arm_grammar(run.arm, g.rules, gstar, adaptation)
        learning = made_for_run if isinstance(made_for_run, LearningGrammar) else None
        drift: list[dict[str, float | int]] = []
        generations: list[list[IndividualRecord]] = []
        for gen, rec in exp.store.individuals(run.key):
            if gen == len(generations):
                generations.append([])
                if learning is not None and gen > 0:  # generation gen varied with gen updates
                    _replay(learning, records[gen - 1], drift)
            generations[gen].append(rec)
            made = individual_log_ratios(rec, gen, gstar if learning is None else learning, g)
            if made is not None:
                arm["ratios"][made[0]] += made[1]
        if learning is not None:
            _replay(learning, records[-1], drift)
            if drift:
                arm["drift"].append(drift)
        fidelity, fitness = generation0_fitness(exp, run.key, generations[0])
        arm["fidelity"].add(fidelity)
        for rec in generations[0]:
            arm["gen0"][rec.origin].append(fitness[rec.idx] / fh)
        arm["gen0_best"][generation0_best_origin(generations[0], records[0].best)] += 1
        last = run.best_index if run.best_index is not None else 0
        arm["ancestry"].append(founder_shares(generations, last))
        arm["first"][first_appearance(generations, last)] += 1
        line = main_line(generations, last)
        arm["line_mutations"].append(line["mutation"] + line["crossover+mutation"])
        arm["new_best"].update(new_best_operators(generations, [r.best for r in records]))
        arm["diversity"].append([r.diversity for r in records])
        for r in records:
            counts = r.extra.get("usage") or {}
            phase = arm["usage"]["generation 0" if r.generation == 0 else "mutations"]
            for key, value in counts.items():
                phase[key] = phase.get(key, 0) + int(value)
    return {
        level: {name: _finish(a) for name, a in sorted(arms.items())}
        for level, arms in sorted(acc.items())
    }


def _replay(
    grammar: LearningGrammar, record: GenerationRecord, drift: list[dict[str, float | int]]
) -> None:
    """Bring a learning grammar past one more generation, through its protocol: the
    update the loop kept in the generation's record (none: an empty one), as a resumed
    run replays it; then note how far it moved, if it says."""
    grammar.replay_all([record.extra.get(grammar.record_key)])
    if isinstance(grammar, Drifting):
        drift.append(dict(grammar.drift()))


def generation0_fitness(
    exp: ExperimentDir, run_key: str, population: Sequence[IndividualRecord]
) -> tuple[str, list[float]]:
    """The fidelity every individual of generation 0 was measured at (the full one if it
    measured them all), and their fitnesses at it."""
    measured: dict[str, dict[str, float]] = {}
    for trial in exp.store.trials(run_key):
        if trial.generation == 0:
            measured.setdefault(trial.fidelity, {})[trial.tables_hash] = trial.fitness
    hashes = {rec.tables_hash for rec in population}
    complete = sorted(f for f, by_hash in measured.items() if hashes <= set(by_hash))
    if not complete:  # a store without trials: the recorded fitnesses
        return "recorded", [rec.fitness for rec in population]
    fidelity = "full" if "full" in complete else complete[0]
    return fidelity, [measured[fidelity][rec.tables_hash] for rec in population]


def generation0_best_origin(population: Sequence[IndividualRecord], best: float) -> str:
    """Where the best of generation 0 (its record's ``best``) came from: ``champion``
    (placed unchanged) or ``init`` (drawn from the grammar). Among equal fitnesses the earlier
    individual, as the loop ranks them; the fitness is the recorded (full-fidelity)
    one, so a grammar-made program counts only when its confirmed fitness won."""
    for rec in sorted(population, key=lambda r: r.idx):
        if rec.fitness == best and rec.fidelity != "screen":
            return rec.origin
    return "unknown"


def _empty() -> dict[str, Any]:
    return {
        "runs": 0,
        "fidelity": set(),
        "ratios": {"init": [], "mutation": []},
        "gen0": {"champion": [], "init": []},
        "gen0_best": Counter(),
        "ancestry": [],
        "first": Counter(),
        "new_best": Counter(),
        "diversity": [],
        "line_mutations": [],
        "usage": {"generation 0": {}, "mutations": {}},
        "drift": [],
    }


def _finish(a: Mapping[str, Any]) -> dict[str, Any]:
    champions, made = a["gen0"]["champion"], a["gen0"]["init"]
    best_champion = max(champions) if champions else math.nan
    runs = len(a["ancestry"])
    shares = {o: [s.get(o, 0.0) for s in a["ancestry"]] for o in (*FOUNDERS, "unknown")}
    longest = max((len(d) for d in a["diversity"]), default=0)
    diversity = [
        float(np.mean([d[i] for d in a["diversity"] if len(d) > i])) for i in range(longest)
    ]
    out: dict[str, Any] = {
        "runs": runs,
        "likelihood": {k: log_ratio_summary(v) for k, v in a["ratios"].items()},
        "generation0": {
            "champion": _spread(champions),
            "init": _spread(made),
            "share_init_beating_best_champion": (
                float(np.mean([x > best_champion for x in made]))
                if made and champions
                else math.nan
            ),
            "fidelity": ", ".join(sorted(a["fidelity"])),
            "best_made_by": dict(sorted(a["gen0_best"].items())),
        },
        "ancestry": {
            "mean_share": {
                o: float(np.mean(v)) if v else math.nan
                for o, v in shares.items()
                if o in FOUNDERS or any(v)
            },
            "per_run": [dict(s) for s in a["ancestry"]],
            "final_best_made_by": dict(sorted(a["first"].items())),
            "mutations_on_main_line": list(a["line_mutations"]),
            "new_best_made_by": dict(sorted(a["new_best"].items())),
        },
        "diversity": diversity,
        "usage": a["usage"],
    }
    if a["drift"]:
        out["online"] = {"drift": _mean_curves(a["drift"])}
    return out


def _mean_curves(curves: Sequence[Sequence[Mapping[str, float | int]]]) -> list[dict[str, Any]]:
    """Generation by generation, each drift number's mean over the runs that got there."""
    longest = max(len(c) for c in curves)
    out = []
    for i in range(longest):
        at = [c[i] for c in curves if len(c) > i]
        means = {k: float(np.mean([d[k] for d in at])) for k in at[0] if k != "updates"}
        out.append({"generation": i, "runs": len(at), **means})
    return out


def drift_table(diagnostics: Mapping[int, Mapping[str, Mapping[str, Any]]]) -> Table | None:
    """Beyond the paper: how far each grammar learned online moved (G*+: from G*), per
    damage level and arm (None without such an arm); summary.json's mechanism has
    every generation."""
    table = Table(
        "Beyond the paper: how far the grammars learned online moved (G*+: from G*)",
        [
            Column("damage", "damage"),
            Column("arm", "arm"),
            Column("runs", "runs"),
            Column("contexts", "contexts"),
            Column("moved at the end", "moved"),
            Column("mean TV after generation 0", "mean_tv_first"),
            Column("mean TV halfway", "mean_tv_half"),
            Column("mean TV at the end", "mean_tv_last"),
            Column("largest TV at the end", "max_tv_last"),
        ],
    )
    for level, arms in diagnostics.items():
        for arm, d in arms.items():
            curve = (d.get("online") or {}).get("drift")
            if not curve:
                continue
            first, half, last = curve[0], curve[len(curve) // 2], curve[-1]
            table.add(
                level,
                arm,
                d["runs"],
                last.get("contexts"),
                last.get("moved"),
                first.get("mean_tv"),
                half.get("mean_tv"),
                last.get("mean_tv"),
                last.get("max_tv"),
            )
    if not table.rows:
        return None
    table.notes = [
        "TV: the total variation distance of a context's distribution from the one it "
        "started with (G*'s for G*+; 0: as it started, 1: disjoint), over every context "
        "with a distribution of its own; each number the mean over the runs. Contexts: "
        "those it started with and those it learned online."
    ]
    return table


def _spread(values: Sequence[float]) -> dict[str, float | int]:
    if not values:
        return {"n": 0, "mean": math.nan, "median": math.nan, "max": math.nan}
    arr = np.asarray(values, dtype=np.float64)
    return {
        "n": int(arr.size),
        "mean": float(arr.mean()),
        "median": float(np.median(arr)),
        "max": float(arr.max()),
    }


def mechanism_table(diagnostics: Mapping[int, Mapping[str, Mapping[str, Any]]]) -> Table:
    """One row per damage level and arm: (a)-(d) in a line each (summary.json has all)."""
    table = Table(
        "How the grammar was used (diagnostics (a)-(d); summary.json: mechanism)",
        [
            Column("damage", "damage"),
            Column("arm", "arm"),
            Column("runs", "runs"),
            Column("LLR gen 0 mean", "llr_init_mean"),
            Column("LLR gen 0 > log 2", "llr_init_above_log2"),
            Column("gen 0 forbidden by G*", "llr_init_forbidden"),
            Column("LLR mutations mean", "llr_mutation_mean"),
            Column("LLR mutations > log 2", "llr_mutation_above_log2"),
            Column("mutations forbidden by G*", "llr_mutation_forbidden"),
            Column("gen 0 champions best Fd/Fh", "gen0_champion_max"),
            Column("gen 0 grammar-made mean / best Fd/Fh", "gen0_init"),
            Column("grammar-made beating the best champion", "gen0_init_beating"),
            Column("gen 0 best made by (runs)", "gen0_best_made_by"),
            Column("final best's pedigree from champions", "ancestry_champion"),
            Column("final best made by", "final_best_made_by"),
            Column("mutations on its main line (mean)", "mutations_on_main_line"),
            Column("new bests made by", "new_best_made_by"),
            Column("diversity gen 0 / last", "diversity"),
            Column("G* fallbacks / choices", "fallbacks"),
        ],
    )
    for level, arms in diagnostics.items():
        for arm, d in arms.items():
            lik, gen0, anc = d["likelihood"], d["generation0"], d["ancestry"]
            div = d["diversity"]
            table.add(
                level,
                arm,
                d["runs"],
                lik["init"]["mean"],
                lik["init"]["share_above_log2"],
                lik["init"]["share_forbidden"],
                lik["mutation"]["mean"],
                lik["mutation"]["share_above_log2"],
                lik["mutation"]["share_forbidden"],
                gen0["champion"]["max"],
                f"{_num(gen0['init']['mean'])} / {_num(gen0['init']['max'])}",
                gen0["share_init_beating_best_champion"],
                _counts(gen0["best_made_by"]),
                anc["mean_share"].get("champion"),
                _counts(anc["final_best_made_by"]),
                float(np.mean(anc["mutations_on_main_line"]))
                if anc["mutations_on_main_line"]
                else None,
                _counts(anc["new_best_made_by"]),
                f"{_num(div[0])} / {_num(div[-1])}" if div else None,
                _fallbacks(d["usage"]),
            )
    table.notes = [
        "LLR: log P_G*(choice) - log P_G(choice) of the rule choices the grammar made in "
        "generation 0 and in mutations (mean over the choices G* allows; > log 2: G* at "
        "least twice as likely as G; in the rows of a grammar learned online, such as "
        "G*+, P_G* is its table as it was when the choice was made). Pedigree: each parent "
        "of a crossover child counts half; the rest of the pedigree goes back to "
        "grammar-made individuals."
    ]
    return table


def _num(value: float | None) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.2f}"


def _counts(counts: Mapping[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in counts.items()) or "-"


def _fallbacks(usage: Mapping[str, Mapping[str, int]]) -> str | None:
    choices = sum(u.get("choices", 0) for u in usage.values())
    falls = sum(
        u.get(k, 0) for u in usage.values() for k in ("unseen_context", "zero_mass", "uniform")
    )
    return f"{falls} / {choices}" if choices else None
