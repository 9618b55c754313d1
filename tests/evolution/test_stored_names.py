"""One word, one meaning in what an experiment writes (docs/glossary.md): a new experiment
writes today's names (the arm, the usage counts, the champions, the random streams, G*),
and one written with the older names (store schema 2) still reads, reports and resumes
as it did. The older experiment is the smoke sweep with every renamed name written back
as the code before the rename wrote it (spelt out here, not taken from
snakebot.migrations, so that a wrong entry there fails)."""

from __future__ import annotations

import csv
import json
import shutil
import sqlite3
from pathlib import Path

import pytest
import yaml
from cli_helpers import one_line_error
from evolution_helpers import SMOKE, invoke, store_rows

from snakebot.config import (
    ExperimentConfig,
    current_spellings,
    dump_yaml,
    load_config,
    old_spellings,
    to_mapping,
)
from snakebot.errors import ConfigError
from snakebot.experiments.adapt import HealthySnapshot, snapshot_meta
from snakebot.migrations import RENAMED_CONFIG_KEYS, STORED_NAMES, current_names, current_value
from snakebot.report import write_reports
from snakebot.report.adapt import summary_arm_runs
from snakebot.results import COLUMNS, load, tables
from snakebot.store.directory import ExperimentDir, config_difference

REPO = Path(__file__).resolve().parents[2]

#: What the code before the rename wrote, place by place: today's name -> the older one.
OLDER = {
    "spec": {"arm": "grammar", "champions": "seeds"},
    "extra": {"usage": "grammar"},
    "meta": {"gstar": "grammar", "healthy_champions": "healthy_seeds"},
    "manifest": {"random_streams": "seeds", "gstar": "grammar"},
}


def _older(record: dict, place: str) -> dict:
    out = dict(record)
    for new, old in OLDER[place].items():
        if new in out:
            out[old] = out.pop(new)
    return out


def _db(directory: Path) -> sqlite3.Connection:
    return sqlite3.connect(directory / "store.sqlite")


def _rows(directory: Path, query: str) -> list[tuple]:
    db = _db(directory)
    try:
        return db.execute(query).fetchall()
    finally:
        db.close()


def written_before_the_rename(source: Path, out: Path) -> Path:
    """A copy of the experiment ``source`` at ``out`` as the code before the rename
    would have written it: store schema 2 with the older names in every spec, extra and
    meta, a placed champion's origin ``seed``, the runs column ``generations``, no views
    of today's columns, the older manifest, and the config key
    ``adaptation.seed_champions``."""
    shutil.copytree(source, out)
    db = _db(out)
    try:
        with db:
            for key, spec in db.execute("SELECT run_key, spec FROM runs").fetchall():
                older = _older(json.loads(spec), "spec")
                db.execute(
                    "UPDATE runs SET spec = ? WHERE run_key = ?",
                    (json.dumps(older, sort_keys=True), key),
                )
            rows = db.execute("SELECT run_key, generation, extra FROM generations").fetchall()
            for key, generation, extra in rows:
                older = _older(json.loads(extra), "extra")
                db.execute(
                    "UPDATE generations SET extra = ? WHERE run_key = ? AND generation = ?",
                    (json.dumps(older, sort_keys=True), key, generation),
                )
            for new, old in OLDER["meta"].items():
                db.execute("UPDATE meta SET key = ? WHERE key = ?", (old, new))
            (config,) = db.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()
            older_config = config.replace("  place_champions:", "  seed_champions:")
            db.execute("UPDATE meta SET value = ? WHERE key = 'config'", (older_config,))
            db.execute("UPDATE individuals SET origin = 'seed' WHERE origin = 'champion'")
            for (view,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'view'"):
                db.execute(f"DROP VIEW {view}")
            db.execute("ALTER TABLE runs RENAME COLUMN last_generation TO generations")
            db.execute("UPDATE meta SET value = '2' WHERE key = 'schema_version'")
    finally:
        db.close()
    (out / "config.yaml").write_text(older_config)
    manifest = json.loads((out / "manifest.json").read_text())
    (out / "manifest.json").write_text(json.dumps(_older(manifest, "manifest"), indent=2))
    return out


@pytest.fixture
def older_adapt(smoke_adapt, tmp_path) -> Path:
    return written_before_the_rename(smoke_adapt, tmp_path / "older")


# -- (a) a new experiment writes today's names -------------------------------------------


def test_a_new_experiment_writes_the_new_names(smoke_evolve, smoke_adapt, tmp_path):
    for directory in (smoke_evolve, smoke_adapt):
        specs = [json.loads(s) for (s,) in _rows(directory, "SELECT spec FROM runs")]
        assert specs and all({"arm", "champions"} <= set(s) for s in specs)
        assert not any({"grammar", "seeds"} & set(s) for s in specs)
        extras = [json.loads(e) for (e,) in _rows(directory, "SELECT extra FROM generations")]
        assert all("usage" in e and "grammar" not in e for e in extras)
        meta = dict(_rows(directory, "SELECT key, value FROM meta"))
        assert meta["schema_version"] == "4"
        origins = {o for (o,) in _rows(directory, "SELECT DISTINCT origin FROM individuals")}
        assert "seed" not in origins and ("champion" in origins) == (directory == smoke_adapt)
        view = _db(directory).execute("SELECT * FROM v_generations")
        assert {f"usage_{c}" for c in ("choices", "zero_mass")} <= {d[0] for d in view.description}
        assert "seed_champions" not in meta["config"] and "place_champions" in meta["config"]
        manifest = json.loads((directory / "manifest.json").read_text())
        assert set(manifest["random_streams"]) == {s["key"] for s in specs}
        assert "seeds" not in manifest and "grammar" not in manifest
        view = _db(directory).execute("SELECT * FROM v_runs")
        assert [d[0] for d in view.description] == list(COLUMNS["runs"])
    assert {
        s["champions"]
        for (s,) in ((json.loads(x),) for (x,) in _rows(smoke_adapt, "SELECT spec FROM runs"))
    } == {2}
    meta = dict(_rows(smoke_adapt, "SELECT key, value FROM meta"))
    assert {"gstar", "healthy_champions"} <= set(meta)
    assert not {"grammar", "healthy_seeds"} & set(meta)
    assert json.loads((smoke_adapt / "manifest.json").read_text())["gstar"].endswith("grammar.json")
    summary = json.loads((smoke_adapt / "summary.json").read_text())
    for level in summary["levels"]:
        assert level["last_generation"] == 2 and "generations" not in level
        for arm, stats in level["arms"].items():
            assert stats["arm"] == arm and "grammar" not in stats
    with open(smoke_adapt / "recovery.csv") as fh:
        assert "arm" in next(csv.reader(fh))
    evolve = json.loads((smoke_evolve / "summary.json").read_text())
    assert all("random_stream" in r and "seed" not in r for r in evolve["runs"])
    assert all("last_generation" in r and "generations" not in r for r in evolve["runs"])
    for directory in (smoke_evolve, smoke_adapt):
        columns = {c[1] for c in _rows(directory, "PRAGMA table_info(runs)")}
        assert "last_generation" in columns and "generations" not in columns
    assert isinstance(evolve["seed"], int)  # the experiment's seed keeps its name
    out = tmp_path / "export"
    assert invoke("export", "--from", smoke_adapt, "--out", out).exit_code == 0
    for table in ("runs", "generations", "individuals", "trials"):
        header = (out / f"{table}.csv").read_text().splitlines()[0].split(",")
        assert "arm" in header and "grammar" not in header, table


# -- (b) an experiment written with the older names reads, reports, resumes as before ---


def test_the_older_names_read_as_the_new_ones(smoke_adapt, older_adapt):
    assert tables(older_adapt) == tables(smoke_adapt)
    with ExperimentDir.open(older_adapt) as old, ExperimentDir.open(smoke_adapt) as new:
        assert old.store.schema_version() == 2
        assert [r.arm for r in old.store.runs()] == [r.arm for r in new.store.runs()]
        assert [r.spec for r in old.store.runs()] == [r.spec for r in new.store.runs()]
        assert old.config() == new.config()
        assert old.config().adaptation.place_champions
        assert HealthySnapshot.stored(snapshot_meta(old.store)) == HealthySnapshot.stored(
            snapshot_meta(new.store)
        )
        assert old.manifest()["random_streams"] == new.manifest()["random_streams"]
        assert old.manifest()["gstar"] == new.manifest()["gstar"]


def test_the_older_names_report_as_before(smoke_adapt, older_adapt, tmp_path):
    newer = tmp_path / "newer"
    shutil.copytree(smoke_adapt, newer)
    outputs = {}
    for directory in (newer, older_adapt):
        with ExperimentDir.open(directory) as exp:
            summary, _ = write_reports(exp, animations=False)
        files = ("recovery.csv", "recovery.md", "programs.md")
        outputs[directory] = (summary, {f: (directory / f).read_text() for f in files})
    assert outputs[older_adapt] == outputs[newer]
    summary = outputs[newer][0]
    assert summary["mechanism"] and summary["levels"]
    for arm in ("G", "G*"):  # a summary as snakebot.report.adapt reads it back
        assert (
            summary_arm_runs(summary, 2, arm)["final"] == summary["levels"][0]["arms"][arm]["final"]
        )


def test_the_older_names_resume_bit_for_bit(smoke_evolve, smoke_adapt, older_adapt):
    """Killed after generation 0 (as test_i2 of the hardening tests makes it), the older
    sweep resumes, its config's seed_champions accepted, to the rows of the sweep that
    ran through; the generations it kept keep their older names."""
    db = _db(older_adapt)
    with db:
        db.execute("DELETE FROM generations WHERE generation > 0")
        db.execute("DELETE FROM individuals WHERE generation > 0")
        db.execute("DELETE FROM trials WHERE generation > 0")
        db.execute("UPDATE runs SET status = 'running'")
    db.close()
    resumed = invoke(
        "adapt",
        "--from",
        smoke_evolve,
        "--out",
        older_adapt,
        "--resume",
        "--quiet",
        "--workers",
        "2",
    )
    assert resumed.exit_code == 0, resumed.output
    assert "note:" not in resumed.output  # its own config.yaml: nothing to say
    old, new = store_rows(older_adapt), store_rows(smoke_adapt)
    for table in ("runs", "trials"):
        assert old[table] == new[table], table
    origin = 3  # the column of store_rows' individuals that holds the origin
    assert [r[:origin] + r[origin + 1 :] for r in old["individuals"]] == [
        r[:origin] + r[origin + 1 :] for r in new["individuals"]
    ]
    # generation 0 keeps the older spelling it was written with, read as today's
    assert {r[origin] for r in old["individuals"] if r[1] == 0} == {"seed", "init"}
    assert [current_value(r[origin], "origin") for r in old["individuals"]] == [
        r[origin] for r in new["individuals"]
    ]
    extra = 12  # the column of store_rows' generations that holds extra
    assert [r[:extra] + r[extra + 1 :] for r in old["generations"]] == [
        r[:extra] + r[extra + 1 :] for r in new["generations"]
    ]
    kept = [json.loads(r[extra]) for r in old["generations"]]
    assert [current_names(e, "extra") for e in kept] == [
        json.loads(r[extra]) for r in new["generations"]
    ]
    assert all(
        ("grammar" in e) == (r[1] == 0) for e, r in zip(kept, old["generations"], strict=True)
    )
    meta = dict(_rows(older_adapt, "SELECT key, value FROM meta"))
    assert meta["migrated_from"] == "2" and meta["schema_version"] == "4"
    columns = {c[1] for c in _rows(older_adapt, "PRAGMA table_info(runs)")}
    assert "last_generation" in columns and "generations" not in columns  # renamed in place
    assert "healthy_seeds" in meta and "grammar" in meta  # read as they are, not rewritten
    assert "seed_champions" in (older_adapt / "config.yaml").read_text()


def test_an_older_export_loads_under_the_new_names(smoke_adapt, tmp_path):
    made = {}
    for fmt in ("csv", "jsonl"):
        out = tmp_path / fmt
        assert invoke("export", "--from", smoke_adapt, "--out", out, "--format", fmt).exit_code == 0
        made[fmt] = load(out)
        for table in COLUMNS:  # as an export made before the rename named the column
            path = out / f"{table}.{fmt}"
            if fmt == "csv":
                lines = path.read_text().splitlines(keepends=True)
                lines[0] = lines[0].replace(",arm,", ",grammar,").replace(",usage_", ",grammar_")
                lines[1:] = [line.replace(",champion,", ",seed,") for line in lines[1:]]
                path.write_text("".join(lines))
            else:
                rows = [json.loads(line) for line in path.read_text().splitlines()]
                path.write_text("".join(json.dumps(_older_row(r)) + "\n" for r in rows))
        older = load(out)
        for table in COLUMNS:
            assert getattr(older, table).equals(getattr(made[fmt], table)), (fmt, table)
        assert set(older.runs["arm"]) == {"G", "G*"}
        assert "champion" in set(older.individuals["origin"])


def _older_row(row: dict) -> dict:
    older = {
        ("grammar" if k == "arm" else k.replace("usage_", "grammar_")): v for k, v in row.items()
    }
    if older.get("origin") == "champion":
        older["origin"] = "seed"
    return older


def test_the_committed_summaries_of_older_versions_still_read():
    """docs/replication keeps summaries written before the rename (not to be edited):
    they read as they always did."""
    for name in ("paper/adapt", "online-arm"):
        summary = json.loads((REPO / "docs" / "replication" / name / "summary.json").read_text())
        level = summary["levels"][0]
        for arm, stats in level["arms"].items():
            assert stats["grammar"] == arm  # written before the rename
            assert summary_arm_runs(summary, level["damage"], arm)["final"] == stats["final"]


# -- (c) the older config key loads and means the same ----------------------------------


def test_the_older_config_key_means_the_new_one(tmp_path):
    data = to_mapping(load_config(ExperimentConfig, SMOKE))
    assert list(RENAMED_CONFIG_KEYS) == ["adaptation.seed_champions"]
    for value in (True, False):
        new = {**data, "adaptation": {**data["adaptation"], "place_champions": value}}
        old = {
            **data,
            "adaptation": {
                ("seed_champions" if k == "place_champions" else k): v
                for k, v in new["adaptation"].items()
            },
        }
        assert old_spellings(old) == [("adaptation.seed_champions", "adaptation.place_champions")]
        assert old_spellings(new) == []
        assert current_spellings(old) == new
        # in the old key's place: a config written back keeps its order
        assert list(current_spellings(old)["adaptation"]) == list(new["adaptation"])
        assert "seed_champions" in old["adaptation"]  # the given mapping is left as it was
        config = load_config(ExperimentConfig, None, old)
        assert config == load_config(ExperimentConfig, None, new)
        assert config.adaptation.place_champions is value
        assert config_difference(yaml.safe_dump(old), dump_yaml(config)) is None
        for version in (4, 5):  # the versions that had the key
            assert load_config(ExperimentConfig, None, {**old, "config_version": version}) == (
                load_config(ExperimentConfig, None, {**new, "config_version": version})
            )
    both = {**data, "adaptation": {**data["adaptation"], "seed_champions": False}}
    with pytest.raises(ConfigError, match="old spelling of 'adaptation.place_champions'"):
        load_config(ExperimentConfig, None, both)


def test_every_renamed_config_key_stays_in_its_section():
    keys = set(to_mapping(ExperimentConfig())["adaptation"])
    for old, new in RENAMED_CONFIG_KEYS.items():
        assert old.rpartition(".")[0] == new.rpartition(".")[0]
        assert new.rpartition(".")[2] in keys and old.rpartition(".")[2] not in keys
    for place, names in STORED_NAMES.items():
        assert names and all(new != old for new, old in names.items()), place


def test_the_older_config_key_on_the_command_line_is_noted(tmp_path):
    data = yaml.safe_load(SMOKE.read_text())
    data["adaptation"]["seed_champions"] = False
    path = tmp_path / "old.yaml"
    path.write_text(yaml.safe_dump(data))
    for args in (
        ["--config", path],
        ["--config", SMOKE, "--set", "adaptation.seed_champions=false"],
    ):
        shown = invoke("config", *args)
        assert shown.exit_code == 0, shown.output
        assert "place_champions: false" in shown.stdout and "seed_champions" not in shown.stdout
        notes = [line for line in shown.stderr.splitlines() if line.startswith("note:")]
        assert notes == [
            "note: config key adaptation.seed_champions is spelt "
            "adaptation.place_champions now; the old spelling still works"
        ]
    # --set gives the key on top of the file's, whichever spelling each uses
    over = invoke("config", "--config", path, "--set", "adaptation.place_champions=true")
    assert over.exit_code == 0 and "place_champions: true" in over.stdout
    # both spellings in one place: which would win is not obvious
    data["adaptation"]["place_champions"] = True
    path.write_text(yaml.safe_dump(data))
    for args in (
        ["--config", path],
        ["--set", "adaptation.seed_champions=false", "--set", "adaptation.place_champions=true"],
    ):
        one_line_error(
            invoke("config", *args),
            "'adaptation.seed_champions' is the old spelling of 'adaptation.place_champions'",
        )
