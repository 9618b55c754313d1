"""`snakegp export`, the SQL views and snakebot.results: the same numbers as the store."""

from __future__ import annotations

import json
import math
import sqlite3

import pandas as pd
from headless import invoke

from snakebot.results import COLUMNS, load

MEAN_FD_FH = (
    "SELECT arm, damage, generation, avg(fd_fh) FROM v_generations "
    "GROUP BY arm, damage, generation ORDER BY arm, damage, generation"
)


def _store(directory, query):
    db = sqlite3.connect(directory / "store.sqlite")
    try:
        return db.execute(query).fetchall()
    finally:
        db.close()


def test_csv_reads_back_with_the_store_numbers_and_types(experiment):
    result = invoke("export", experiment)
    assert result.exit_code == 0, result.output
    out = experiment / "export"
    runs = pd.read_csv(out / "runs.csv", dtype={"segments": "string", "seed": "string"})
    generations = pd.read_csv(out / "generations.csv")
    individuals = pd.read_csv(out / "individuals.csv")
    assert list(runs.columns) == list(COLUMNS["runs"])
    assert list(generations.columns) == list(COLUMNS["generations"])
    assert list(individuals.columns) == list(COLUMNS["individuals"])
    # Real numeric columns: no "not reached" strings, no packed segments.
    for column in ("best", "mean", "std", "cpu_s"):
        assert generations[column].dtype == "float64", column
    assert generations["generation"].dtype == "int64" and individuals["valid"].dtype == "bool"
    assert individuals["fitness"].dtype == "float64"
    # The same numbers as the store, to the last bit.
    stored = _store(
        experiment,
        "SELECT run_key, generation, best, mean FROM generations ORDER BY run_key, generation",
    )
    got = generations.sort_values(["run_key", "generation"])[
        ["run_key", "generation", "best", "mean"]
    ]
    assert [tuple(r) for r in got.itertuples(index=False)] == stored
    fitness = _store(
        experiment, "SELECT fitness FROM individuals ORDER BY run_key, generation, idx"
    )
    ordered = individuals.sort_values(["run_key", "generation", "idx"])
    assert ordered["fitness"].tolist() == [f for (f,) in fitness]


def test_views_answer_the_mean_fd_fh_per_arm_and_generation(adapt_report):
    rows = _store(adapt_report["dir"], MEAN_FD_FH)
    assert {r[0] for r in rows} == {"G", "G*"} and {r[1] for r in rows} == {2}
    frames = load(adapt_report["dir"])
    expected = frames.generations.groupby(["arm", "damage", "generation"]).fd_fh.mean()
    for arm, damage, generation, mean in rows:
        assert math.isclose(mean, expected[(arm, damage, generation)], rel_tol=1e-12)
    runs = _store(adapt_report["dir"], "SELECT arm, damage, segments FROM v_runs")
    assert set(runs) == {("G", 2, "3;10"), ("G*", 2, "3;10")}


def test_results_api_types(adapt_report):
    frames = load(adapt_report["dir"])
    for name, columns in COLUMNS.items():
        frame = getattr(frames, name)
        assert {c: str(t) for c, t in frame.dtypes.items()} == {
            c: str(pd.Series(dtype=t).dtype) for c, t in columns.items()
        }, name
    assert set(frames.runs["arm"]) == {"G", "G*"}
    assert frames.runs["fh"].notna().all() and (frames.runs["damage"] == 2).all()
    assert frames.individuals["parent_a"].notna().any()  # genealogy: offspring know parents


def test_jsonl_and_parquet(experiment, tmp_path):
    assert invoke("export", experiment, "--format", "jsonl", "--out", tmp_path / "j").exit_code == 0
    lines = (tmp_path / "j" / "generations.jsonl").read_text().splitlines()
    first = json.loads(lines[0])
    assert set(first) == set(COLUMNS["generations"])
    result = invoke(
        "export", experiment, "--format", "parquet", "--out", tmp_path / "p", "--no-individuals"
    )
    assert result.exit_code == 0, result.output
    table = pd.read_parquet(tmp_path / "p" / "generations.parquet")
    assert len(table) == len(lines) and not (tmp_path / "p" / "individuals.parquet").exists()


def test_an_old_store_gains_views_on_export(experiment):
    db = sqlite3.connect(experiment / "store.sqlite")
    for view in ("v_runs", "v_generations", "v_individuals"):
        db.execute(f"DROP VIEW {view}")
    db.commit()
    db.close()
    assert invoke("export", experiment, "--no-individuals").exit_code == 0
    assert _store(experiment, "SELECT count(*) FROM v_generations")[0][0] > 0


def test_top_lists_the_hall_of_fame(evolve_report):
    result = invoke("top", evolve_report["dir"], "-k", "3", "--json")
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)
    assert [r["rank"] for r in rows] == [1, 2, 3]
    assert rows[0]["fitness"] == max(
        f for (f,) in _store(evolve_report["dir"], "SELECT fitness FROM individuals")
    )
    assert len({(r["horizontal"], r["vertical"]) for r in rows}) == 3
    assert [r["fitness"] for r in rows] == sorted((r["fitness"] for r in rows), reverse=True)
    one = json.loads(invoke("top", evolve_report["dir"], "--run", "run-01", "--json").stdout)
    assert {r["run_key"] for r in one} == {"run-01"}
    assert invoke("top", evolve_report["dir"], "--run", "nope").exit_code == 2
