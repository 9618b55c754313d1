"""The best-of-run programs of a healthy (evolve) experiment directory.

``learn-grammar`` learns G* from these programs; ``adapt`` places them (the champions)
in generation 0 of its runs. They come from the experiment's store (its best/ files and
summary.json may be deleted, damaged or another experiment's); an experiment with
unfinished runs is refused unless ``allow_partial``. A directory without a store (made
by hand) is read from its ``summary.json``, whose runs name their best-of-run genotype
file (``best_xml`` or ``best_sexp``, inside the directory) and fitness."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from snakebot.errors import StoreError
from snakebot.experiments.best_of_run import best_genotype
from snakebot.experiments.grammars import experiment_rules
from snakebot.gp import Genotype, load_genotype
from snakebot.grammar import LearnedGrammar, SourceProgram
from snakebot.grammar.cfg import RuleSet, default_rules
from snakebot.grammar.learned import check_options
from snakebot.reading import read_text
from snakebot.store.database import DB_NAME
from snakebot.store.directory import SUMMARY_NAME, ExperimentDir


@dataclass(frozen=True)
class ListedProgram:
    """One run's best-of-run genotype as the summary lists it."""

    run: int  # the run's number
    key: str | None  # its run key ("run-03"), when the summary gives one
    fitness: float
    file: str  # relative to the experiment directory
    genotype: Genotype


def best_programs(
    directory: str | Path,
    rules: RuleSet | None = None,
    kind: str | None = None,
    allow_partial: bool = False,
) -> list[ListedProgram]:
    """The best-of-run programs of an experiment, in run order; with ``kind``, it must
    be that kind of experiment. They are read with the experiment's own grammar
    (``rules``: with that one, which must then read them)."""
    directory = Path(directory)
    if (directory / DB_NAME).is_file():
        return _stored_programs(directory, rules, kind, allow_partial)
    summary_path = directory / SUMMARY_NAME
    runs = _summary_runs(directory, summary_path, kind)
    programs: list[ListedProgram] = []
    for index, run in enumerate(runs):
        if not isinstance(run, dict):
            raise StoreError(f"{summary_path}: runs[{index}] is not an object")
        if run.get("status") == "unfinished":
            continue
        fitness = run.get("best_fitness")
        if isinstance(fitness, bool) or not isinstance(fitness, int | float):
            raise StoreError(
                f"{summary_path}: runs[{index}] has no best fitness (is that run finished?)"
            )
        relative = run.get("best_xml") or run.get("best_sexp")
        if not isinstance(relative, str):
            raise StoreError(f"{summary_path}: runs[{index}] names no best_xml or best_sexp file")
        if not (directory / relative).resolve().is_relative_to(directory.resolve()):
            raise StoreError(f"{summary_path}: runs[{index}] names a file outside {directory}")
        run_id = run.get("run", index)
        key = run.get("key")
        programs.append(
            ListedProgram(
                run_id if isinstance(run_id, int) and not isinstance(run_id, bool) else index,
                key if isinstance(key, str) else None,
                float(fitness),
                relative,
                load_genotype(directory / relative, rules),  # no store: the packaged grammar
            )
        )
    if not programs:
        raise StoreError(f"{directory} has no finished run with a best-of-run genotype")
    return programs


def _stored_programs(
    directory: Path, rules: RuleSet | None, kind: str | None, allow_partial: bool
) -> list[ListedProgram]:
    with ExperimentDir.open(directory, check=True) as exp:
        if kind is not None and exp.kind != kind:
            raise StoreError(
                f"{directory} is an {exp.kind} experiment, not an {kind} one (the healthy "
                "experiment whose best-of-run programs G* is learned from and adapt starts from)"
            )
        config = exp.config()  # refuses a store that is not its directory's
        runs = exp.store.runs()
        finished = [run for run in runs if run.finished]
        expected = config.runs if exp.kind == "evolve" else len(runs)
        if not finished or (len(finished) < expected and not allow_partial):
            done = {run.key for run in finished}
            missing = [run.key for run in runs if run.key not in done]
            more = expected - len(runs)
            parts = [f"{', '.join(missing)} unfinished"] if missing else []
            parts += [f"{more} not started"] if more > 0 else []
            raise StoreError(
                f"{directory} is not finished: {len(finished)} of {expected} runs have a "
                f"best-of-run ({'; '.join(parts) or 'none'}); continue it with `snakegp {exp.kind} "
                f"--out {directory} --resume`"
                + (", or give --allow-partial to use the finished runs" if finished else "")
            )
        programs = []
        for run in finished:
            genotype = best_genotype(exp, run)
            if rules is not None:
                genotype = Genotype.from_xml(genotype.to_xml(), rules, label=run.key)
            programs.append(
                ListedProgram(
                    run.ordinal,
                    run.key,
                    float(run.best_fitness or 0.0),
                    exp.relative(exp.best_paths(run.key)["xml"]),
                    genotype,
                )
            )
        return programs


def directory_rules(directory: Path) -> RuleSet:
    """The grammar of an experiment directory: its store's (the packaged grammar for a
    directory without a store, made by hand from a summary.json)."""
    if (directory / DB_NAME).is_file():
        return experiment_rules(directory)
    return default_rules()


def _summary_runs(directory: Path, summary_path: Path, kind: str | None) -> list[Any]:
    if not directory.exists():
        raise StoreError(f"{directory}: no such experiment directory")
    if not directory.is_dir():
        raise StoreError(f"{directory}: not a directory")
    if not summary_path.is_file():
        raise StoreError(
            f"{directory}: no {SUMMARY_NAME} (is it a finished evolve experiment directory?)"
        )
    try:
        summary = json.loads(read_text(summary_path, "JSON", StoreError, kind="json"))
    except (json.JSONDecodeError, RecursionError) as exc:
        raise StoreError(f"{summary_path}: cannot read it as JSON ({exc})") from None
    if kind is not None and isinstance(summary, dict) and summary.get("kind") != kind:
        raise StoreError(f"{directory} is not an {kind} experiment")
    runs = summary.get("runs") if isinstance(summary, dict) else None
    if not isinstance(runs, list) or not runs:
        raise StoreError(f'{summary_path}: no "runs" list of best-of-run programs')
    return runs


def learn_from_experiment(
    directory: str | Path,
    *,
    context_depth: int = 1,
    reward: str = "count",
    smoothing: float = 0.0,
    rules: RuleSet | None = None,
    allow_partial: bool = False,
) -> LearnedGrammar:
    """G* learned from the best-of-run programs of an evolve experiment directory, over
    the grammar they were evolved with (the experiment's; ``rules``: that one)."""
    check_options(context_depth, reward, smoothing)
    # an experiment's store says its kind: G* is learned from an evolve experiment's
    # best-of-run programs only (an adaptation's are of mixed arms and damages)
    _kind = "evolve" if (Path(directory) / DB_NAME).is_file() else None
    if rules is None:
        rules = directory_rules(Path(directory))
    programs = [
        SourceProgram.of(p.genotype, p.fitness, p.run, p.file)
        for p in best_programs(directory, rules, kind=_kind, allow_partial=allow_partial)
    ]
    return LearnedGrammar.learn(
        programs,
        context_depth=context_depth,
        reward=reward,
        smoothing=smoothing,
        rules=rules,
        source=str(directory),
    )
