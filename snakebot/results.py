"""An experiment's results as tidy tables: one row per run, per generation, per individual.

Every value the store keeps inside JSON text (a run's arm, damaged segments,
seed and Fh; a generation's Fd/Fh) is a column of its own here, with a type:

    from snakebot.results import load
    results = load("runs/damage")          # pandas DataFrames (pip install 'snakegp[results]')
    results = load("runs/damage/export")   # the same, from what `snakegp export` wrote
    g = results.generations
    g.groupby(["damage", "arm", "generation"]).fd_fh.mean()
    programs = genotypes(results.individuals.genotype_xml, "runs/damage")  # its own grammar

:func:`tables` gives the same rows as plain lists of dicts (no pandas needed);
``snakegp export`` writes them as CSV, JSON lines or Parquet. The store itself
holds the same columns as SQL views (``v_runs``, ``v_generations``,
``v_individuals``, ``v_trials``; :data:`snakebot.store.database.VIEWS`).
docs/results.md describes every column: type, unit, fidelity, meaning.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from snakebot.errors import ConfigError
from snakebot.migrations import STORED_NAMES, current_names, current_value
from snakebot.reading import read_text
from snakebot.records import RunRecord
from snakebot.store.database import FIDELITY_STAT_COLUMNS, SIZE_COLUMNS
from snakebot.store.directory import ExperimentDir

#: Columns of each table, in order, with their types (what pandas gets; docs/results.md
#: says what each means). The store's views (:data:`snakebot.store.database.VIEWS`) have
#: the same columns in the same order.
RUN_COLUMNS: dict[str, str] = {
    "run_key": "string",
    "ordinal": "int64",
    "kind": "string",
    "arm": "string",
    "damage": "int64",
    "segments": "string",
    "seed": "string",
    "spawn_key": "string",
    "fh": "float64",
    "status": "string",
    "termination": "string",
    "best_fitness": "float64",
    "best_generation": "Int64",
    "best_index": "Int64",
    "last_generation": "Int64",
    "gait": "string",
    "direction_deg": "float64",
    "displacement_m": "float64",
    "final_fd_fh": "float64",
}
GENERATION_COLUMNS: dict[str, str] = {
    "run_key": "string",
    "arm": "string",
    "damage": "int64",
    "generation": "int64",
    "best": "float64",
    "mean": "float64",
    "median": "float64",
    "worst": "float64",
    "std": "float64",
    **{c: "Int64" if c.startswith("n_") else "float64" for c in FIDELITY_STAT_COLUMNS},
    "fd_fh": "float64",
    "diversity": "float64",
    "requested": "int64",
    "simulated": "int64",
    "confirmed": "Int64",
    "confirmation_trials": "Int64",
    "stopped": "Int64",
    "invalid": "int64",
    "invalid_share": "float64",
    "usage_choices": "Int64",
    "usage_unseen_context": "Int64",
    "usage_zero_mass": "Int64",
    "usage_uniform": "Int64",
    "size_h_mean": "float64",
    "size_h_max": "Int64",
    "depth_h_mean": "float64",
    "depth_h_max": "Int64",
    "size_v_mean": "float64",
    "size_v_max": "Int64",
    "depth_v_mean": "float64",
    "depth_v_max": "Int64",
    "cpu_s": "float64",
    "wall_s": "float64",
}
INDIVIDUAL_COLUMNS: dict[str, str] = {
    "run_key": "string",
    "arm": "string",
    "damage": "int64",
    "generation": "int64",
    "idx": "int64",
    "origin": "string",
    "parent_a": "Int64",
    "parent_b": "Int64",
    "mutated_expression": "string",
    "mutated_node": "Int64",
    "fitness": "float64",
    "fidelity": "string",
    "valid": "bool",
    "reason": "string",
    "direction_deg": "float64",
    "displacement_m": "float64",
    "size_h": "Int64",
    "depth_h": "Int64",
    "size_v": "Int64",
    "depth_v": "Int64",
    "tables_hash": "string",
    "genotype_xml": "string",
}
TRIAL_COLUMNS: dict[str, str] = {
    "run_key": "string",
    "arm": "string",
    "damage": "int64",
    "generation": "int64",
    "fidelity": "string",
    "tables_hash": "string",
    "fitness": "float64",
    "valid": "bool",
    "reason": "string",
    "direction_deg": "float64",
    "displacement_m": "float64",
    "dx": "float64",
    "dy": "float64",
    "cpu_s": "float64",
}
COLUMNS = {
    "runs": RUN_COLUMNS,
    "generations": GENERATION_COLUMNS,
    "individuals": INDIVIDUAL_COLUMNS,
    "trials": TRIAL_COLUMNS,
}
#: The tables that ``individuals=False`` leaves out (they are large).
LARGE_TABLES = ("individuals", "trials")
#: The dtype map an export writes beside its CSV files (:func:`load` applies it).
DTYPES_NAME = "dtypes.json"


def tables(directory: str | Path, individuals: bool = True) -> dict[str, list[dict[str, Any]]]:
    """The tidy rows of an experiment directory: ``runs``, ``generations`` and (unless
    ``individuals`` is False) ``individuals`` and ``trials``, read-only from its store
    in one read transaction (a running experiment's later commits are not mixed in)."""
    with ExperimentDir.open(Path(directory)) as exp, exp.store.snapshot():
        return _tables(exp, individuals)


def _tables(exp: ExperimentDir, individuals: bool) -> dict[str, list[dict[str, Any]]]:
    runs = exp.store.runs()
    sizes_of = exp.store.population_sizes()
    out: dict[str, list[dict[str, Any]]] = {"runs": [], "generations": []}
    for run in runs:
        generations = exp.store.generations(run.key)
        label = {"run_key": run.key, "arm": run.arm, "damage": len(run.damaged)}
        fd_fh = [g.extra.get("fd_fh") for g in generations]
        out["runs"].append(_run_row(exp.kind, run, fd_fh[-1] if fd_fh else None))
        for g in generations:
            sizes = g.sizes or {}
            out["generations"].append(
                {
                    **label,
                    "generation": g.generation,
                    "best": g.best,
                    "mean": g.mean,
                    "median": g.median,
                    "worst": g.worst,
                    "std": g.std,
                    **{c: g.extra.get(c) for c in FIDELITY_STAT_COLUMNS},
                    "fd_fh": g.extra.get("fd_fh"),
                    "diversity": g.diversity,
                    "requested": g.requested,
                    "simulated": g.simulated,
                    "confirmed": g.extra.get("confirmed"),
                    "confirmation_trials": g.extra.get("confirmation_trials"),
                    "stopped": g.extra.get("stopped"),
                    "invalid": g.invalid,
                    "invalid_share": g.invalid / max(1, sizes_of.get((run.key, g.generation), 0)),
                    **_usage_columns(g.extra.get("usage")),
                    **{k: sizes.get(k) for k in SIZE_COLUMNS},
                    "cpu_s": g.cpu_s,
                    "wall_s": g.wall_s,
                }
            )
    if individuals:
        out["individuals"] = [
            {
                "run_key": run.key,
                "arm": run.arm,
                "damage": len(run.damaged),
                "generation": gen,
                "idx": i.idx,
                "origin": i.origin,
                "parent_a": (i.parents + (None, None))[0],
                "parent_b": (i.parents + (None, None))[1],
                "mutated_expression": i.mutated[0] if i.mutated else "",
                "mutated_node": i.mutated[1] if i.mutated else None,
                "fitness": i.fitness,
                "fidelity": i.fidelity,
                "valid": i.valid,
                "reason": i.reason,
                "direction_deg": i.direction_deg,
                "displacement_m": i.displacement_m,
                "size_h": i.shape.size_h if i.shape else None,
                "depth_h": i.shape.depth_h if i.shape else None,
                "size_v": i.shape.size_v if i.shape else None,
                "depth_v": i.shape.depth_v if i.shape else None,
                "tables_hash": i.tables_hash,
                "genotype_xml": i.genotype_xml,
            }
            for run in runs
            for gen, i in exp.store.individuals(run.key)
        ]
        out["trials"] = [
            {
                "run_key": run.key,
                "arm": run.arm,
                "damage": len(run.damaged),
                "generation": t.generation,
                "fidelity": t.fidelity,
                "tables_hash": t.tables_hash,
                "fitness": t.fitness,
                "valid": t.valid,
                "reason": t.reason,
                "direction_deg": t.direction_deg,
                "displacement_m": t.displacement_m,
                "dx": t.dx,
                "dy": t.dy,
                "cpu_s": t.cpu_s,
            }
            for run in runs
            for t in exp.store.trials(run.key)
        ]
    return out


def _run_row(kind: str, run: RunRecord, final: float | None) -> dict[str, Any]:
    spec = run.spec
    return {
        "run_key": run.key,
        "ordinal": run.ordinal,
        "kind": kind,
        "arm": run.arm,
        "damage": len(run.damaged),
        "segments": ";".join(map(str, run.damaged)),
        "seed": str(spec.get("seed")),
        "spawn_key": ";".join(map(str, spec.get("spawn_key", []))),
        "fh": spec.get("fh"),
        "status": run.status,
        "termination": run.termination,
        "best_fitness": run.best_fitness,
        "best_generation": run.best_generation,
        "best_index": run.best_index,
        "last_generation": run.last_generation,
        "gait": run.result.get("gait"),
        "direction_deg": run.result.get("direction_deg"),
        "displacement_m": run.result.get("displacement_m"),
        "final_fd_fh": final,
    }


@dataclass(frozen=True)
class Results:
    """The tidy tables of an experiment as pandas DataFrames."""

    runs: Any
    generations: Any
    individuals: Any
    trials: Any


def load(directory: str | Path, individuals: bool = True) -> Results:
    """:func:`tables` as pandas DataFrames with the column types of :data:`COLUMNS`, from
    an experiment directory or from what ``snakegp export`` wrote (CSV read with the
    dtype map beside it, so integers stay integers and text stays text; JSON lines;
    Parquet). ImportError without pandas."""
    try:
        import pandas as pd
    except ImportError as exc:
        raise ImportError(
            "snakebot.results.load needs pandas: pip install 'snakegp[results]'"
        ) from exc
    path = Path(directory)
    if is_export(path):
        frames = _read_export(pd, path, individuals)
    else:
        rows = tables(path, individuals)
        frames = {name: _frame(pd, rows.get(name, []), name) for name in COLUMNS}
    return Results(frames["runs"], frames["generations"], frames["individuals"], frames["trials"])


def is_export(path: Path) -> bool:
    """Whether ``path`` is a directory ``snakegp export`` wrote (not an experiment)."""
    return not (path / "store.sqlite").exists() and any(
        (path / f"runs.{ext}").is_file() for ext in ("csv", "jsonl", "parquet")
    )


def _frame(pd: Any, rows: list[dict[str, Any]], name: str) -> Any:
    return pd.DataFrame(rows, columns=list(COLUMNS[name])).astype(COLUMNS[name])


def _read_export(pd: Any, path: Path, individuals: bool) -> dict[str, Any]:
    """The tables of an export directory; a table it lacks is empty. An export made
    before a column or value was renamed (``grammar``, now ``arm``; the origin ``seed``,
    now ``champion``) is read under today's names."""
    frames = {}
    for name, columns in COLUMNS.items():
        found = [path / f"{name}.{ext}" for ext in ("csv", "jsonl", "parquet")]
        found = [f for f in found if f.is_file()]
        if not found or (name in LARGE_TABLES and not individuals):
            frames[name] = _frame(pd, [], name)
            continue
        file = found[0]
        if file.suffix == ".parquet":
            frame = _current_columns(pd.read_parquet(file))
        elif file.suffix == ".jsonl":
            lines = read_text(file, "JSON", kind="json").splitlines()
            frame = pd.DataFrame(
                [current_names(json.loads(line), "columns") for line in lines],
                columns=list(columns),
            )
        else:
            # Every cell as text first: an empty cell is missing (NA) in a number column
            # and the empty string in a text column (a valid trial's reason).
            frame = _current_columns(pd.read_csv(file, dtype=str, keep_default_na=False))
            for column, dtype in columns.items():
                if dtype == "bool":
                    frame[column] = frame[column].map({"True": True, "False": False})
                elif dtype != "string":
                    frame[column] = pd.to_numeric(frame[column].replace("", None))
        if "origin" in frame.columns:  # an older export's spelling of an origin
            frame["origin"] = frame["origin"].map(lambda o: current_value(o, "origin"))
        frames[name] = frame.reindex(columns=list(columns)).astype(columns)
    return frames


def _current_columns(frame: Any) -> Any:
    """A DataFrame of an export with its columns under today's names."""
    renamed = {
        old: new
        for new, old in STORED_NAMES["columns"].items()
        if old in frame.columns and new not in frame.columns
    }
    return frame.rename(columns=renamed)


def hall_of_fame(
    directory: str | Path, run_key: str | None = None, k: int = 10, fidelity: str = "full"
) -> list[dict[str, Any]]:
    """The ``k`` fittest distinct genotypes of one run (or of all), each with the
    generation and position where it first reached that fitness. ``fidelity`` ranks
    only the fitnesses of that level (``full``: what the experiment records as its
    results; ``screen``: the cheap first looks) or ``all`` of them together."""
    from snakebot.experiments.grammars import experiment_rules
    from snakebot.gp import Genotype

    if fidelity not in ("full", "screen", "all"):
        raise ConfigError(f"fidelity must be full, screen or all, got {fidelity!r}")
    with ExperimentDir.open(Path(directory)) as exp, exp.store.snapshot():
        keys = [r.key for r in exp.store.runs()]
        rules = experiment_rules(exp)
        if run_key is not None and run_key not in keys:
            raise ConfigError(f"{directory} has no run {run_key!r} (its runs: {', '.join(keys)})")
        best: dict[tuple[str, str], dict[str, Any]] = {}
        for key in [run_key] if run_key else keys:
            for gen, ind in exp.store.individuals(key):
                if fidelity != "all" and ind.fidelity != fidelity:
                    continue
                seen = best.get((key, ind.genotype_xml))
                if seen is None or ind.fitness > seen["fitness"]:
                    best[(key, ind.genotype_xml)] = {
                        "run_key": key,
                        "generation": gen,
                        "idx": ind.idx,
                        "fitness": ind.fitness,
                        "fidelity": ind.fidelity,
                        "origin": ind.origin,
                        "xml": ind.genotype_xml,
                    }
    ranked = sorted(best.values(), key=lambda r: (-r["fitness"], r["run_key"], r["generation"]))
    out = []
    for rank, row in enumerate(ranked[:k], start=1):
        genotype = Genotype.from_xml(row.pop("xml"), rules)
        horizontal, vertical = genotype.sexprs()
        sizes, depths = genotype.sizes(), genotype.depths()
        out.append(
            {
                "rank": rank,
                **row,
                "size_h": sizes[0],
                "depth_h": depths[0],
                "size_v": sizes[1],
                "depth_v": depths[1],
                "horizontal": horizontal,
                "vertical": vertical,
            }
        )
    return out


def _usage_columns(counts: dict[str, int] | None) -> dict[str, int | None]:
    """A generation's usage counts, the grammar's choices and fallbacks (None for a
    store written before they were kept)."""
    counts = counts or {}
    names = ("choices", "unseen_context", "zero_mass", "uniform")
    return {f"usage_{n}": counts.get(n) for n in names}


def experiment_grammar(path: str | Path) -> Any:
    """The grammar (RuleSet) of the experiment at ``path``, or of the experiment an export
    at ``path`` was made from (its default place, ``DIR/export``, is inside it); a
    ``.bnf`` file is read as itself. A one-line ConfigError otherwise."""
    from snakebot.experiments.grammars import experiment_rules
    from snakebot.gp.language import load_grammar_file

    path = Path(path)
    if path.suffix == ".bnf":
        return load_grammar_file(path)
    if (path / "store.sqlite").is_file():
        return experiment_rules(path)
    if is_export(path) and (path.parent / "store.sqlite").is_file():
        return experiment_rules(path.parent)
    raise ConfigError(
        f"{path} is no experiment, nor an export inside one: give the experiment the export "
        "was made from (or its grammar.bnf) as grammar="
    )


def genotypes(xmls: Any, grammar: str | Path) -> list[Any]:
    """The genotypes of the ``genotype_xml`` values ``xmls`` (a column of
    :func:`load`'s individuals, or any sequence of strings), read with the grammar of
    the experiment ``grammar`` names (:func:`experiment_grammar`): an experiment made
    with a grammar file of its own decodes only with that grammar."""
    from snakebot.gp import Genotype

    rules = experiment_grammar(grammar)
    return [Genotype.from_xml(str(x), rules) for x in xmls]
