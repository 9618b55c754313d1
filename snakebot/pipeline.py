"""The paper end to end: healthy runs, G*, the adaptation sweep, the reports.

``OUT`` holds one directory per stage and what joins them::

    OUT/config.yaml        the effective config (a changed config is refused)
    OUT/healthy/           the evolve experiment, with grammar.json (G*)
    OUT/adapt/             the adaptation sweep at every damage level of the config
    OUT/champions.json     each healthy best-of-run measured at the reference
    OUT/report.html        links both reports, with the champion check and the results
    OUT/pipeline.json      when each stage ended

Each stage is kept once finished and resumed when interrupted (the stages'
own ``--resume``: the result is that of an uninterrupted run), so running the
same command again continues where it stopped.
"""

from __future__ import annotations

import datetime as dt
import json
from collections.abc import Callable
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Any

from snakebot.config import ExperimentConfig, dump_yaml, load_experiment_config
from snakebot.errors import StoreError
from snakebot.evolution.loop import OnGeneration
from snakebot.execution import Executor
from snakebot.experiments.adapt import evenly_damaged, run_adapt
from snakebot.experiments.best_of_run import best_genotype
from snakebot.experiments.evolve import run_evolve
from snakebot.experiments.healthy import learn_from_experiment
from snakebot.fidelity import reference_fidelity
from snakebot.gp import measure_genotype
from snakebot.grammar import save_grammar
from snakebot.report import write_reports
from snakebot.report.adapt import banner, sweep_stats
from snakebot.store.database import DB_NAME
from snakebot.store.directory import (
    CONFIG_NAME,
    DirectoryLock,
    ExperimentDir,
    config_difference,
)
from snakebot.store.files import dump_json, write_atomic

STAGES = ("healthy", "grammar", "adapt", "report")
PIPELINE_NAME = "pipeline.json"
CHAMPIONS_NAME = "champions.json"
#: A champion that keeps less than this share of its fitness at the reference is an
#: artefact of the simulator (docs/physics.md).
ARTEFACT_KEEP = 0.8

Say = Callable[[str], None]


@dataclass(frozen=True)
class Pipeline:
    config: ExperimentConfig
    out: Path

    @property
    def healthy(self) -> Path:
        return self.out / "healthy"

    @property
    def adapt(self) -> Path:
        return self.out / "adapt"

    def total_generations(self) -> int:
        """An upper bound of the generations to commit (for the progress display's ETA)."""
        c = self.config
        levels = len(c.adaptation.damage_levels)
        return c.runs * (c.evolution.max_generations + 1) + levels * 2 * c.adaptation.runs * (
            c.adaptation.max_generations + 1
        )


def open_pipeline(config: ExperimentConfig, out: Path) -> tuple[Pipeline, DirectoryLock]:
    """Check ``out`` (empty, or this pipeline's with the same config) and lock it."""
    config_yaml = dump_yaml(config)
    if out.exists() and not out.is_dir():
        raise StoreError(f"--out {out} is a file, not a directory")
    if out.exists() and any(out.iterdir()):
        if not (out / CONFIG_NAME).is_file() or (out / DB_NAME).exists():
            raise StoreError(
                f"{out} holds something other than a reproduce run: give an empty or new --out"
            )
        started = (out / CONFIG_NAME).read_text(encoding="utf-8")
        if (difference := config_difference(started, config_yaml)) is not None:
            raise StoreError(
                f"{out}: {difference} differs from the config this pipeline started with; "
                "give the same config (or another --out)"
            )
        config = load_experiment_config(out / CONFIG_NAME)
    out.mkdir(parents=True, exist_ok=True)
    lock = DirectoryLock.take(out)
    pipeline = Pipeline(config, out)
    for stage_dir in (pipeline.healthy, pipeline.adapt):
        if stage_dir.exists() and any(stage_dir.iterdir()) and not (stage_dir / DB_NAME).exists():
            lock.release()
            raise StoreError(
                f"{stage_dir} is not an experiment directory (no {DB_NAME}); move it away "
                "and run the command again"
            )
    if not (out / CONFIG_NAME).is_file():
        write_atomic(out / CONFIG_NAME, config_yaml)
    return pipeline, lock


def reproduce(
    pipeline: Pipeline,
    executor: Executor,
    on_generation: OnGeneration | None = None,
    say: Say = lambda _text: None,
) -> dict[str, Any]:
    """Run (or continue) every stage; returns what OUT/pipeline.json holds."""
    done = _read(pipeline.out / PIPELINE_NAME)
    for stage in STAGES:
        if stage in done.get("finished", {}):
            say(f"[{stage}] finished before; kept")
            continue
        say(f"[{stage}] starting")
        _STAGE_RUNNERS[stage](pipeline, executor, on_generation, say)
        done.setdefault("finished", {})[stage] = _now()
        write_atomic(pipeline.out / PIPELINE_NAME, dump_json(done))
        say(f"[{stage}] finished")
    return done


def _healthy(pipeline: Pipeline, executor: Executor, on_generation: Any, _say: Say) -> None:
    resume = (pipeline.healthy / DB_NAME).exists()
    run_evolve(pipeline.config, pipeline.healthy, executor, resume=resume,
               on_generation=on_generation).close()  # fmt: skip


def _grammar(pipeline: Pipeline, _executor: Executor, _on_generation: Any, _say: Say) -> None:
    with ExperimentDir.open(pipeline.healthy) as exp:
        write_reports(exp)  # summary.json: the best-of-run programs G* learns from
    grammar = learn_from_experiment(pipeline.healthy)
    save_grammar(grammar, pipeline.healthy / "grammar.json", pipeline.healthy / "grammar.csv")


def _adapt(pipeline: Pipeline, executor: Executor, on_generation: Any, _say: Say) -> None:
    config = pipeline.config
    damage = {n: evenly_damaged(n, config.physics) for n in config.adaptation.damage_levels}
    resume = (pipeline.adapt / DB_NAME).exists()
    run_adapt(config, pipeline.healthy, pipeline.adapt, executor, damage, resume=resume,
              on_generation=on_generation).close()  # fmt: skip


def _report(pipeline: Pipeline, _executor: Executor, _on_generation: Any, say: Say) -> None:
    with ExperimentDir.open(pipeline.healthy) as exp:
        write_reports(exp, html=True, animations=True, echo=say)
    with ExperimentDir.open(pipeline.adapt) as exp:
        write_reports(exp, html=True, animations=False, echo=say)
    champions = champion_check(pipeline)
    write_atomic(pipeline.out / "report.html", overview_html(pipeline, champions))


def champion_check(pipeline: Pipeline) -> list[dict[str, Any]]:
    """Each healthy best-of-run's fitness at the reference (OUT/champions.json, made once)."""
    path = pipeline.out / CHAMPIONS_NAME
    if path.is_file():
        return list(_read(path).get("champions", []))
    with ExperimentDir.open(pipeline.healthy) as exp:
        physics = exp.config().physics
        reference = reference_fidelity(physics)
        rows = []
        for run in exp.store.finished_runs():
            at_reference = measure_genotype(reference, best_genotype(exp, run))
            recorded = float(run.best_fitness or 0.0)
            keeps = at_reference.fitness / recorded if recorded > 0 else None
            rows.append({
                "run": run.key, "fitness": recorded, "reference": at_reference.fitness,
                "keeps": keeps, "artefact": keeps is not None and keeps < ARTEFACT_KEEP,
            })  # fmt: skip
    write_atomic(path, dump_json({"reference": reference.describe(), "champions": rows}))
    return rows


def overview_html(pipeline: Pipeline, champions: list[dict[str, Any]]) -> str:
    """OUT/report.html: the headline numbers, the champion check, links to both reports."""
    with ExperimentDir.open(pipeline.healthy) as healthy:
        summary = _read(pipeline.healthy / "summary.json")
        warning = banner(healthy)
    with ExperimentDir.open(pipeline.adapt) as adapt:
        fh, levels = sweep_stats(adapt)
    rows = "".join(
        f"<tr><td>{escape(c['run'])}</td><td class=num>{c['fitness']:.1f}</td>"
        f"<td class=num>{c['reference']:.1f}</td><td class=num>"
        f"{'' if c['keeps'] is None else format(c['keeps'], '.0%')}</td>"
        f"<td>{'artefact' if c['artefact'] else ''}</td></tr>"
        for c in champions
    )
    artefacts = sum(c["artefact"] for c in champions)
    sentences = "".join(f"<li>{escape(lv.sentence())}</li>" for lv in levels)
    text = warning.strip("> *\n").replace("**", "")
    note = f'<p class="banner">{escape(text)}</p>' if warning else ""
    name = escape(pipeline.config.name)
    headline = escape(str(summary.get("summary", "")))
    head = "<tr><th>run</th><th>fitness</th><th>at the reference</th><th>keeps</th><th></th></tr>"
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
headings): {artefacts} of {len(champions)} keep less than {ARTEFACT_KEEP:.0%} of their fitness.</p>
<table>{head}{rows}</table>
<h2>Adaptation to damage (Fh = {fh:.2f})</h2>
<ul>{sentences}</ul>
<p><a href="adapt/report.html">The adaptation report</a> (recovery table, Fig. 8, statistics).</p>
</body></html>
"""


_STAGE_RUNNERS: dict[str, Callable[[Pipeline, Executor, Any, Say], None]] = {
    "healthy": _healthy,
    "grammar": _grammar,
    "adapt": _adapt,
    "report": _report,
}


def _read(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, ValueError) as exc:
        raise StoreError(f"cannot read {path}: {exc}") from None
    return data if isinstance(data, dict) else {}


def _now() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
