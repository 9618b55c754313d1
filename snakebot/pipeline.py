"""The paper end to end: healthy runs, G*, the adaptation sweep, the reports.

``OUT`` holds one directory per stage and what joins them::

    OUT/config.yaml        the effective config (a changed config is refused)
    OUT/healthy/           the evolve experiment, with grammar.json (G*)
    OUT/adapt/             the adaptation sweep at every damage level of the config
    OUT/champions.json     each healthy best-of-run measured at the reference and in MuJoCo
    OUT/report.html        links both reports, with the champion check and the results
    OUT/pipeline.json      when each stage ended

Each stage is kept once finished and resumed when interrupted (the stages'
own ``--resume``: the result is that of an uninterrupted run), so running the
same command again continues where it stopped.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Any

from snakebot.config import ExperimentConfig, dump_yaml, load_experiment_config
from snakebot.errors import OutputError, StoreError
from snakebot.evolution.loop import OnGeneration
from snakebot.execution import Executor
from snakebot.experiments.adapt import (
    HealthySnapshot,
    level_damage,
    run_adapt,
    snapshot_meta,
    sweep_size,
)
from snakebot.experiments.best_of_run import best_genotype
from snakebot.experiments.evolve import run_evolve
from snakebot.experiments.healthy import best_programs, learn_from_experiment
from snakebot.fidelity import (
    ARTEFACT_KEEP,
    is_artefact,
    kept_share,
    reference_fidelity,
    transfer_fidelity,
)
from snakebot.gp import measure_genotype
from snakebot.grammar import default_rules, load_learned_grammar, save_grammar
from snakebot.grammar.files import to_json
from snakebot.measures import fitness_choice
from snakebot.migrations import learned_grammar_digest
from snakebot.reading import read_bytes, read_text
from snakebot.report import write_reports
from snakebot.report.adapt import SweepStats, banner, sweep_stats
from snakebot.store.database import DB_NAME
from snakebot.store.directory import (
    CONFIG_NAME,
    HALF_CREATED,
    LOCK_NAME,
    DirectoryLock,
    ExperimentDir,
    config_difference,
    now,
)
from snakebot.store.files import dump_json, write_atomic

STAGES = ("healthy", "grammar", "adapt", "report")
PIPELINE_NAME = "pipeline.json"
CHAMPIONS_NAME = "champions.json"

Say = Callable[[str], None]


@dataclass(frozen=True)
class Pipeline:
    """The ``reproduce`` pipeline of one config in ``out``: its stages' directories."""

    config: ExperimentConfig
    out: Path

    @property
    def healthy(self) -> Path:
        """The healthy experiment's directory, ``OUT/healthy``."""
        return self.out / "healthy"

    @property
    def adapt(self) -> Path:
        """The adaptation sweep's directory, ``OUT/adapt``."""
        return self.out / "adapt"

    def total_generations(self) -> int:
        """An upper bound of the generations to commit (for the progress display's ETA)."""
        c = self.config
        levels = len(c.adaptation.damage_levels)
        return c.runs * (c.evolution.max_generations + 1) + sweep_size(c, levels) * (
            c.adaptation.max_generations + 1
        )


class PipelineLocks:
    """The locks of OUT and of its stage directories, held for the whole pipeline: no
    other command can write a stage between two of the pipeline's stages."""

    def __init__(self, locks: list[DirectoryLock]) -> None:
        self._locks = locks

    def release(self) -> None:
        """Release every lock, the stages' first."""
        for lock in reversed(self._locks):
            lock.release()


def open_pipeline(config: ExperimentConfig, out: Path) -> tuple[Pipeline, PipelineLocks]:
    """Check ``out`` (empty, or this pipeline's with the same config) and lock it and its
    stage directories."""
    config_yaml = dump_yaml(config)
    if out.exists() and not out.is_dir():
        raise StoreError(f"--out {out} is a file, not a directory")
    if out.exists() and any(out.iterdir()):
        if not (out / CONFIG_NAME).is_file() or (out / DB_NAME).exists():
            raise StoreError(
                f"{out} holds something other than a reproduce run: give an empty or new --out"
            )
        started = read_text(out / CONFIG_NAME, "config", StoreError)
        if (difference := config_difference(started, config_yaml)) is not None:
            raise StoreError(
                f"{out}: {difference} differs from the config this pipeline started with; "
                "give the same config (or another --out)"
            )
        config = load_experiment_config(out / CONFIG_NAME)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError.of(exc, out) from None
    locks = PipelineLocks([DirectoryLock.take(out)])
    pipeline = Pipeline(config, out)
    try:
        for stage_dir in (pipeline.healthy, pipeline.adapt):
            unknown = stage_dir.exists() and any(
                p.name not in HALF_CREATED | {LOCK_NAME} for p in stage_dir.iterdir()
            )
            if unknown and not (stage_dir / DB_NAME).exists():
                raise StoreError(
                    f"{stage_dir} is not an experiment directory (no {DB_NAME}); move it "
                    "away and run the command again"
                )
            stage_dir.mkdir(exist_ok=True)
            locks._locks.append(DirectoryLock.take(stage_dir, lend=True))
        if not (out / CONFIG_NAME).is_file():
            write_atomic(out / CONFIG_NAME, config_yaml)
    except BaseException:
        locks.release()
        raise
    return pipeline, locks


def reproduce(
    pipeline: Pipeline,
    executor: Executor,
    on_generation: OnGeneration | None = None,
    say: Say = lambda _text: None,
) -> dict[str, Any]:
    """Run (or continue) every stage; returns what OUT/pipeline.json holds.

    A stage pipeline.json calls finished is kept only if what it made is still
    there and still what the next stages were made from; otherwise it runs again
    (the stages are deterministic), and so does every stage after it."""
    done = _read(pipeline.out / PIPELINE_NAME)
    finished = done.setdefault("finished", {})
    again = False
    for stage in STAGES:
        problem = _STAGE_CHECKS[stage](pipeline, done) if stage in finished else None
        if stage in finished and problem is None and not again:
            say(f"[{stage}] finished before; kept")
            continue
        if stage in finished:
            say(f"[{stage}] {problem or 'an earlier stage ran again'}: running it again")
            del finished[stage]
            write_atomic(pipeline.out / PIPELINE_NAME, dump_json(done))
        again = True
        say(f"[{stage}] starting")
        _STAGE_RUNNERS[stage](pipeline, executor, on_generation, say)
        finished[stage] = now()
        if stage == "grammar":
            done["grammar_sha256"] = _digest(pipeline.healthy / "grammar.json")
        write_atomic(pipeline.out / PIPELINE_NAME, dump_json(done))
        say(f"[{stage}] finished")
    return done


def _check_healthy(pipeline: Pipeline, _done: dict[str, Any]) -> str | None:
    """Why the healthy stage is not what this pipeline made (None: it is)."""
    if not (pipeline.healthy / DB_NAME).is_file():
        return f"{pipeline.healthy} has no {DB_NAME}"
    with ExperimentDir.open(pipeline.healthy, check=True) as exp:
        started = exp.store.meta("config") or ""
        difference = config_difference(started, dump_yaml(pipeline.config))
        if exp.kind != "evolve" or difference is not None:
            raise StoreError(
                f"{pipeline.healthy} holds another experiment than this pipeline's "
                f"({difference or 'not an evolve experiment'}): move it away and run the "
                "command again"
            )
        if len(exp.store.finished_runs()) < pipeline.config.runs:
            return f"{pipeline.healthy} has unfinished runs"
    return None


def _check_grammar(pipeline: Pipeline, done: dict[str, Any]) -> str | None:
    path = pipeline.healthy / "grammar.json"
    if not path.is_file():
        return f"{path} is missing"
    if done.get("grammar_sha256") not in (None, _digest(path)):
        return f"{path} changed"
    return None


def _check_adapt(pipeline: Pipeline, _done: dict[str, Any]) -> str | None:
    if not (pipeline.adapt / DB_NAME).is_file():
        return f"{pipeline.adapt} has no {DB_NAME}"
    _check_adapt_sources(pipeline)
    c = pipeline.config
    with ExperimentDir.open(pipeline.adapt, check=True) as exp:
        if len(exp.store.finished_runs()) < sweep_size(c, len(c.adaptation.damage_levels)):
            return f"{pipeline.adapt} has unfinished runs"
    return None


def _check_adapt_sources(pipeline: Pipeline) -> None:
    """Refuse an adaptation sweep made from another healthy experiment or G* than the
    ones OUT/healthy holds now: its report would mix two experiments."""
    with ExperimentDir.open(pipeline.adapt, check=True) as exp:
        meta = snapshot_meta(exp.store)  # a sweep of store schema 2: its older names
    snapshot = HealthySnapshot.stored(meta)
    if snapshot is None:
        return
    champions = tuple(p.genotype.to_xml() for p in best_programs(pipeline.healthy, kind="evolve"))
    grammar = _tables(to_json(load_learned_grammar(pipeline.healthy / "grammar.json")))
    if snapshot.champions_xml != champions or _tables(snapshot.grammar_json) != grammar:
        raise StoreError(
            f"{pipeline.adapt} was adapted from another healthy experiment or G* than "
            f"{pipeline.healthy} holds now: move one of them away and run the command again"
        )


def _check_report(pipeline: Pipeline, _done: dict[str, Any]) -> str | None:
    for path in (pipeline.out, pipeline.healthy, pipeline.adapt):
        if not (path / "report.html").is_file():
            return f"{path / 'report.html'} is missing"
    return None


def _tables(grammar_json: str) -> dict[str, Any]:
    """A learned grammar but where it was learned (a moved OUT is the same pipeline),
    its grammar by digest: a table written before grammar.json recorded its grammar
    was learned over the packaged one."""
    data = json.loads(grammar_json)
    data.pop("source", None)
    data["grammar_sha256"] = learned_grammar_digest(
        data.pop("grammar", None), default_rules().digest
    )
    return dict(data)


def _digest(path: Path) -> str:
    return hashlib.sha256(read_bytes(path, "learned grammar", StoreError)).hexdigest()


def _healthy(pipeline: Pipeline, executor: Executor, on_generation: Any, _say: Say) -> None:
    resume = (pipeline.healthy / DB_NAME).exists()
    (pipeline.out / CHAMPIONS_NAME).unlink(missing_ok=True)  # measured from the old runs
    run_evolve(
        pipeline.config, pipeline.healthy, executor, resume=resume, on_generation=on_generation
    ).close()


def _grammar(pipeline: Pipeline, _executor: Executor, _on_generation: Any, _say: Say) -> None:
    with ExperimentDir.open(pipeline.healthy) as exp:
        write_reports(exp)  # summary.json: the best-of-run programs G* learns from
    grammar = learn_from_experiment(pipeline.healthy)
    save_grammar(grammar, pipeline.healthy / "grammar.json", pipeline.healthy / "grammar.csv")


def _adapt(pipeline: Pipeline, executor: Executor, on_generation: Any, _say: Say) -> None:
    config = pipeline.config
    damage = level_damage(config)
    resume = (pipeline.adapt / DB_NAME).exists()
    if resume:
        _check_adapt_sources(pipeline)
    run_adapt(
        config,
        pipeline.healthy,
        pipeline.adapt,
        executor,
        damage,
        resume=resume,
        on_generation=on_generation,
    ).close()


def _report(pipeline: Pipeline, _executor: Executor, _on_generation: Any, say: Say) -> None:
    with ExperimentDir.open(pipeline.healthy) as exp:
        write_reports(exp, html=True, animations=True, echo=say)
    with ExperimentDir.open(pipeline.adapt) as exp:
        stats = sweep_stats(exp)  # once, for the adapt report and the overview
        write_reports(exp, html=True, animations=False, echo=say, stats=stats)
    champions = champion_check(pipeline)
    write_atomic(pipeline.out / "report.html", overview_html(pipeline, champions, stats))


def champion_check(pipeline: Pipeline) -> list[dict[str, Any]]:
    """Each healthy best-of-run's fitness at the reference and in MuJoCo, each as a share
    of its recorded fitness (OUT/champions.json, made once). The MuJoCo columns are None
    where MuJoCo is not installed."""
    from snakebot import mujoco_engine

    path = pipeline.out / CHAMPIONS_NAME
    if path.is_file():
        return list(_read(path).get("champions", []))
    with ExperimentDir.open(pipeline.healthy) as exp:
        config = exp.config()
        physics = config.physics
        # the fitness the experiment recorded, so that the shares compare like with like
        fitness = fitness_choice(config.evolution.fitness)
        reference = reference_fidelity(physics, fitness=fitness)
        transfer = transfer_fidelity(physics, fitness) if mujoco_engine.available() else None
        rows = []
        for run in exp.store.finished_runs():
            genotype = best_genotype(exp, run)
            at_reference = measure_genotype(reference, genotype).fitness
            recorded = float(run.best_fitness or 0.0)
            in_mujoco = None if transfer is None else measure_genotype(transfer, genotype).fitness
            keeps = kept_share(at_reference, recorded)
            transfers = None if in_mujoco is None else kept_share(in_mujoco, recorded)
            rows.append(
                {
                    "run": run.key,
                    "fitness": recorded,
                    "reference": at_reference,
                    "keeps": keeps,
                    "artefact": is_artefact(keeps),
                    "mujoco": in_mujoco,
                    "mujoco_keeps": transfers,
                    "mujoco_artefact": None if in_mujoco is None else is_artefact(transfers),
                }
            )
    engines = {"mujoco": None if transfer is None else transfer.describe()}
    write_atomic(path, dump_json({"reference": reference.describe(), **engines, "champions": rows}))
    return rows


def overview_html(
    pipeline: Pipeline, champions: list[dict[str, Any]], stats: SweepStats | None = None
) -> str:
    """OUT/report.html: the headline numbers, the champion check, links to both reports;
    ``stats``: the adapt experiment's :func:`sweep_stats` when the caller has them."""
    with ExperimentDir.open(pipeline.healthy) as healthy:
        summary = _read(pipeline.healthy / "summary.json")
        warning = banner(healthy)
    if stats is None:
        with ExperimentDir.open(pipeline.adapt) as adapt:
            stats = sweep_stats(adapt)
    fh, levels = stats
    rows = "".join(
        f"<tr><td>{escape(c['run'])}</td><td class=num>{c['fitness']:.1f}</td>"
        f"<td class=num>{c['reference']:.1f}</td><td class=num>{_percent(c['keeps'])}</td>"
        f"<td>{'artefact' if c['artefact'] else ''}</td>"
        f"<td class=num>{'' if c.get('mujoco') is None else format(c['mujoco'], '.1f')}</td>"
        f"<td class=num>{_percent(c.get('mujoco_keeps'))}</td>"
        f"<td>{'artefact' if c.get('mujoco_artefact') else ''}</td></tr>"
        for c in champions
    )
    artefacts = sum(c["artefact"] for c in champions)
    measured = [c for c in champions if c.get("mujoco") is not None]
    transfer = (
        f"In MuJoCo (the same body in another engine, the same four headings): "
        f"{sum(bool(c['mujoco_artefact']) for c in measured)} of {len(measured)} keep less "
        f"than {ARTEFACT_KEEP:.0%}."
        if measured
        else "Not measured in MuJoCo: pip install 'snakegp[mujoco]' to add that column."
    )
    said = [lv.sentence() for lv in levels]
    said += [text for lv in levels if (text := lv.extension_sentence())]  # other arms, apart
    sentences = "".join(f"<li>{escape(text)}</li>" for text in said)
    text = warning.strip("> *\n").replace("**", "")
    note = f'<p class="banner">{escape(text)}</p>' if warning else ""
    name = escape(pipeline.config.name)
    headline = escape(str(summary.get("summary", "")))
    head = (
        "<tr><th>run</th><th>fitness</th><th>at the reference</th><th>keeps</th><th></th>"
        "<th>in MuJoCo</th><th>keeps</th><th></th></tr>"
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>snakegp reproduce: {name}</title>
<style>body {{ font-family: sans-serif; max-width: 60rem; margin: 1rem auto; padding: 0 1rem; }}
table {{ border-collapse: collapse; }} th, td {{ border: 1px solid #ccc; padding: 0.2rem 0.5rem; }}
td.num {{ text-align: right; }} .banner {{ background: #fff3cd; padding: 0.5rem; }}</style>
</head><body>
<h1>snakegp reproduce: {name}</h1>{note}
<h2>Healthy Snakebot</h2>
<p>{headline} (<a href="healthy/report.html">the healthy report</a>).</p>
<h3>Champions at the reference</h3>
<p>Each best-of-run measured again at the reference (dWorldStep at 1.25 ms, the mean of four
headings): {artefacts} of {len(champions)} keep less than {ARTEFACT_KEEP:.0%} of their fitness.
{escape(transfer)}</p>
<table>{head}{rows}</table>
<h2>Adaptation to damage (Fh = {fh:.2f})</h2>
<ul>{sentences}</ul>
<p><a href="adapt/report.html">The adaptation report</a> (recovery table, Fig. 8, statistics).</p>
</body></html>
"""


_STAGE_CHECKS: dict[str, Callable[[Pipeline, dict[str, Any]], str | None]] = {
    "healthy": _check_healthy,
    "grammar": _check_grammar,
    "adapt": _check_adapt,
    "report": _check_report,
}

_STAGE_RUNNERS: dict[str, Callable[[Pipeline, Executor, Any, Say], None]] = {
    "healthy": _healthy,
    "grammar": _grammar,
    "adapt": _adapt,
    "report": _report,
}


def _percent(share: float | None) -> str:
    return "" if share is None else format(share, ".0%")


def _read(path: Path) -> dict[str, Any]:
    try:
        if not path.exists():
            return {}
        data = json.loads(read_text(path, "JSON", StoreError, kind="json"))
    except (ValueError, RecursionError) as exc:
        raise StoreError(f"cannot read {path}: {exc}") from None
    return data if isinstance(data, dict) else {}
