"""docs/results.md, the views and the exports: every column described, the same
columns and values everywhere, typed files written as one set, the docs example."""

from __future__ import annotations

import json
import math
import re
import shutil
import sqlite3
from pathlib import Path

import pandas as pd
import pytest
from headless import REPO, invoke

import snakebot
from snakebot.results import COLUMNS, DTYPES_NAME, load, tables
from snakebot.store.database import VIEW_NAMES

DOC = REPO / "docs" / "results.md"
VIEW_OF = {
    "runs": "v_runs",
    "generations": "v_generations",
    "individuals": "v_individuals",
    "trials": "v_trials",
}


def _view(directory: Path, view: str) -> tuple[list[str], list[tuple]]:
    db = sqlite3.connect(directory / "store.sqlite")
    try:
        cursor = db.execute(f"SELECT * FROM {view}")
        return [d[0] for d in cursor.description], cursor.fetchall()
    finally:
        db.close()


def _documented() -> dict[str, set[str]]:
    """The columns each table section of docs/results.md describes."""
    out: dict[str, set[str]] = {}
    section = None
    for line in DOC.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            words = line[3:].split()
            section = words[0] if words and words[0] in COLUMNS else None
            out.setdefault(section or "", set())
        elif section and line.startswith("| `"):
            first_cell = line.split("|")[1]
            out[section] |= set(re.findall(r"`([a-z_]+)`", first_cell))
    return out


def test_every_column_of_every_view_and_export_is_documented(experiment):
    assert invoke("export", experiment).exit_code == 0
    documented = _documented()
    for name, view in VIEW_OF.items():
        exported = pd.read_csv(experiment / "export" / f"{name}.csv", nrows=0).columns
        view_columns, _ = _view(experiment, view)
        assert set(COLUMNS[name]) <= documented[name], set(COLUMNS[name]) - documented[name]
        assert set(view_columns) <= documented[name]
        # views and exports: the same columns, in the same order
        assert view_columns == list(exported) == list(COLUMNS[name])
    assert set(VIEW_NAMES) == set(VIEW_OF.values())


def _same(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        return a is not None and b is not None and (a == b or math.isnan(a) and math.isnan(b))
    return a == b


def test_views_hold_the_values_of_the_exported_tables(experiment):
    rows = tables(experiment)
    for name, view in VIEW_OF.items():
        columns, view_rows = _view(experiment, view)
        key = {
            "runs": ["ordinal"],
            "generations": ["run_key", "generation"],
            "individuals": ["run_key", "generation", "idx"],
            "trials": ["run_key", "fidelity", "tables_hash"],
        }[name]
        ours = sorted(rows[name], key=lambda r: [r[k] for k in key])
        theirs = sorted(
            (dict(zip(columns, r, strict=True)) for r in view_rows),
            key=lambda r: [r[k] for k in key],
        )
        assert len(ours) == len(theirs) > 0
        for a, b in zip(ours, theirs, strict=True):
            for column in columns:
                x, y = a[column], b[column]
                if isinstance(x, bool):
                    y = bool(y)
                assert x == y or (x is None and y is None) or _same(x, y), (name, column, x, y)


def test_csv_export_reads_back_typed_and_equal_to_the_store(experiment):
    assert invoke("export", experiment).exit_code == 0
    export = experiment / "export"
    dtypes = json.loads((export / DTYPES_NAME).read_text())
    assert dtypes == {name: dict(columns) for name, columns in COLUMNS.items()}
    from_store, from_csv = load(experiment), load(export)
    for name in COLUMNS:
        pd.testing.assert_frame_equal(getattr(from_store, name), getattr(from_csv, name))
    assert len(from_csv.trials) > 0  # the trials table is exported
    individuals = from_csv.individuals
    assert str(individuals.parent_a.dtype) == "Int64" and individuals.valid.dtype == bool
    assert (individuals.reason.fillna("x") == "").any()  # a valid trial's reason: ""
    generation_0 = individuals[individuals.generation == 0]
    assert generation_0.parent_a.isna().all()


def test_export_is_one_set_without_stale_tables_or_leftovers(experiment):
    assert invoke("export", experiment).exit_code == 0
    assert invoke("export", experiment, "--no-individuals").exit_code == 0
    names = sorted(p.name for p in (experiment / "export").iterdir())
    assert names == ["dtypes.json", "generations.csv", "runs.csv"]
    assert not [p for p in experiment.iterdir() if p.name.startswith(".export")]
    assert invoke("export", experiment, "--format", "jsonl").exit_code == 0
    names = sorted(p.name for p in (experiment / "export").iterdir())
    assert names == [f"{n}.jsonl" for n in sorted(COLUMNS)]
    for name in COLUMNS:
        pd.testing.assert_frame_equal(
            getattr(load(experiment), name), getattr(load(experiment / "export"), name)
        )


def test_export_leaves_no_half_set_after_a_kill(experiment):
    # what a SIGKILL between the two renames of the swap leaves: the old set aside
    # and the new one unrenamed, under the PID of a process that no longer exists
    assert invoke("export", experiment).exit_code == 0
    dead = 2**22 + 12345  # above the kernel's pid_max default
    (experiment / f".export.new-{dead}").mkdir()
    (experiment / f".export.old-{dead}").mkdir()
    assert invoke("export", experiment).exit_code == 0
    assert not [p.name for p in experiment.iterdir() if p.name.startswith(".export")]


def test_export_refuses_an_out_holding_other_files(experiment, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    result = invoke("export", experiment, "--out", out)
    assert result.exit_code == 2
    assert "notes.txt" in result.output and len(result.output.strip().splitlines()) == 1
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_an_older_stores_views_are_replaced(experiment):
    db = sqlite3.connect(experiment / "store.sqlite")
    db.execute("DROP VIEW v_runs")
    db.execute("CREATE VIEW v_runs AS SELECT run_key FROM runs")
    db.commit()
    db.close()
    assert invoke("export", experiment).exit_code == 0
    columns, _ = _view(experiment, "v_runs")
    assert columns == list(COLUMNS["runs"])


def test_the_docs_example_runs_and_recomputes_the_champion(evolve_report, tmp_path, monkeypatch):
    code = DOC.read_text(encoding="utf-8").split("```python\n")[1].split("```")[0]
    runs = tmp_path / "runs"
    runs.mkdir()
    shutil.copytree(evolve_report["dir"], runs / "quick")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, str(DOC), "exec"), {})
    assert (tmp_path / "convergence.png").stat().st_size > 0


def test_measure_is_the_recorded_fitness_of_every_run(experiment):
    damaged_of = {r["run_key"]: r["segments"] for r in tables(experiment, False)["runs"]}
    for run in tables(experiment, False)["runs"]:
        segments = tuple(int(s) for s in damaged_of[run["run_key"]].split(";") if s)
        best = experiment / "best" / f"{run['run_key']}.xml"
        assert snakebot.measure(best, experiment, segments) == run["best_fitness"]
    assert snakebot.simulate_trial is snakebot.simulate  # the raw core keeps its old name


def test_plot_functions_return_figures(evolve_report):
    from matplotlib.figure import Figure

    from snakebot.analysis.figures import plot_convergence

    frames = load(evolve_report["dir"]).generations
    curves = {k: g.best.tolist() for k, g in frames.groupby("run_key")}
    figure = plot_convergence(curves)
    assert isinstance(figure, Figure) and len(figure.axes) == 1
    assert len(figure.axes[0].lines) >= len(curves)


def test_load_without_pandas_is_an_import_error(evolve_report, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)  # what `import pandas` fails on
    with pytest.raises(ImportError, match=r"pip install 'snakegp\[results\]'"):
        load(evolve_report["dir"])
    assert tables(evolve_report["dir"])["runs"]  # the plain rows need no pandas


def test_tables_are_one_snapshot_while_an_experiment_commits(experiment, monkeypatch):
    # A generation committed by another process while the tables are being read (here:
    # between reading the runs and the generations) must not show up in half of them.
    from snakebot.store.database import Store

    read_generations = Store.generations
    committed = []

    def commit_meanwhile(self, run_key):
        if not committed:
            db = sqlite3.connect(experiment / "store.sqlite")
            with db:
                last = db.execute(
                    "SELECT max(generation) FROM generations WHERE run_key = ?", (run_key,)
                ).fetchone()[0]
                for table in ("generations", "individuals"):
                    columns = [r[1] for r in db.execute(f"PRAGMA table_info({table})")]
                    values = ", ".join(
                        "generation + 1" if c == "generation" else c for c in columns
                    )
                    db.execute(
                        f"INSERT INTO {table} ({', '.join(columns)}) SELECT {values} "
                        f"FROM {table} WHERE run_key = ? AND generation = ?",
                        (run_key, last),
                    )
            db.close()
            committed.append((run_key, last + 1))
        return read_generations(self, run_key)

    monkeypatch.setattr(Store, "generations", commit_meanwhile)
    rows = tables(experiment)
    assert committed
    seen = {(g["run_key"], g["generation"]) for g in rows["generations"]}
    assert {(i["run_key"], i["generation"]) for i in rows["individuals"]} == seen
    assert committed[0] not in seen  # the state when the read began, whole
    monkeypatch.undo()
    assert committed[0] in {
        (g["run_key"], g["generation"]) for g in tables(experiment)["generations"]
    }
