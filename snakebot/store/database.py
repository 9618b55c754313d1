"""The results store of an experiment directory: one SQLite file in WAL mode.

Every generation of every run is written in one transaction (its statistics
and all its individuals), so an interrupted experiment resumes from the last
committed generation. The store knows records only: no GP, no physics.
Runs of a sweep proceed concurrently in threads of one process, so every
access goes through one lock.
"""

from __future__ import annotations

import errno
import json
import os
import sqlite3
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import Any

from snakebot.errors import OutputError, StoreError
from snakebot.migrations import (
    RENAMED_COLUMNS,
    SCHEMA_1_FIDELITY,
    SCHEMA_VERSION,
    STORE_SCHEMAS,
    STORED_VALUES,
    added_columns,
    current_names,
    current_value,
)
from snakebot.records import (
    GenerationRecord,
    IndividualRecord,
    RunRecord,
    TreeShape,
    TrialRecord,
)

DB_NAME = "store.sqlite"

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    run_key TEXT PRIMARY KEY,
    ordinal INTEGER NOT NULL,
    spec TEXT NOT NULL,
    status TEXT NOT NULL DEFAULT 'running',
    termination TEXT,
    best_fitness REAL,
    best_generation INTEGER,
    best_index INTEGER,
    last_generation INTEGER,
    result TEXT
);
CREATE TABLE IF NOT EXISTS generations (
    run_key TEXT NOT NULL,
    generation INTEGER NOT NULL,
    best REAL NOT NULL,
    mean REAL NOT NULL,
    median REAL NOT NULL,
    worst REAL NOT NULL,
    diversity REAL NOT NULL,
    requested INTEGER NOT NULL,
    simulated INTEGER NOT NULL,
    invalid INTEGER NOT NULL,
    wall_s REAL NOT NULL,
    rng_state TEXT NOT NULL,
    extra TEXT NOT NULL DEFAULT '{}',
    PRIMARY KEY (run_key, generation)
);
CREATE TABLE IF NOT EXISTS individuals (
    run_key TEXT NOT NULL,
    generation INTEGER NOT NULL,
    idx INTEGER NOT NULL,
    origin TEXT NOT NULL,
    genotype_xml TEXT NOT NULL,
    tables_hash TEXT NOT NULL,
    fitness REAL NOT NULL,
    valid INTEGER NOT NULL,
    reason TEXT NOT NULL,
    direction_deg REAL NOT NULL,
    displacement_m REAL NOT NULL,
    PRIMARY KEY (run_key, generation, idx)
);
"""

#: Every column added since schema 1 (snakebot.migrations.STORE_SCHEMAS): a store of an
#: older schema is migrated when it is resumed, and read as it is otherwise. Schema 2
#: also added the ``trials`` table (every measured fitness: the evaluation cache).
ADDED_COLUMNS = added_columns()
TRIALS_SCHEMA = """
CREATE TABLE IF NOT EXISTS trials (
    run_key TEXT NOT NULL,
    fidelity TEXT NOT NULL,
    tables_hash TEXT NOT NULL,
    generation INTEGER NOT NULL,
    fitness REAL NOT NULL,
    valid INTEGER NOT NULL,
    reason TEXT NOT NULL,
    direction_deg REAL NOT NULL,
    displacement_m REAL NOT NULL,
    cpu_s REAL NOT NULL,
    PRIMARY KEY (run_key, fidelity, tables_hash)
);
"""


SIZE_COLUMNS = tuple(name for name, _ in ADDED_COLUMNS["generations"][2:])

#: Per-fidelity logbook statistics, kept in a generation's ``extra`` (``n_full``, ...).
FIDELITY_STAT_COLUMNS = tuple(
    f"{stat}_{level}"
    for level in ("full", "screen")
    for stat in ("n", "best", "mean", "std", "worst")
)


def _current_origin_sql(column: str) -> str:
    """SQL giving ``column``'s origin under today's spelling (an older store's ``seed``)."""
    cases = " ".join(f"WHEN '{old}' THEN '{new}'" for new, old in STORED_VALUES["origin"].items())
    return f"CASE {column} {cases} ELSE {column} END"


#: The store's tables with what JSON text holds as real columns (what
#: ``sqlite3 store.sqlite 'SELECT * FROM v_generations'`` shows): the same columns, in
#: the same order, as :data:`snakebot.results.COLUMNS` and ``snakegp export`` (a test
#: checks it; docs/results.md describes each). Made with every store this version
#: opens for writing; an older store's views are replaced then.
VIEWS = (
    """CREATE VIEW v_runs AS
SELECT run_key, ordinal, (SELECT value FROM meta WHERE key = 'kind') AS kind,
       coalesce(json_extract(spec, '$.arm'), json_extract(spec, '$.grammar'), 'G') AS arm,
       coalesce(json_array_length(json_extract(spec, '$.damaged')), 0) AS damage,
       coalesce((SELECT group_concat(value, ';') FROM json_each(json_extract(spec, '$.damaged'))),
                '') AS segments,
       spec -> '$.seed' AS seed,
       coalesce((SELECT group_concat(value, ';')
                 FROM json_each(json_extract(spec, '$.spawn_key'))), '') AS spawn_key,
       json_extract(spec, '$.fh') AS fh,
       status, termination, best_fitness, best_generation, best_index, last_generation,
       json_extract(result, '$.gait') AS gait,
       json_extract(result, '$.direction_deg') AS direction_deg,
       json_extract(result, '$.displacement_m') AS displacement_m,
       (SELECT json_extract(g.extra, '$.fd_fh') FROM generations g
        WHERE g.run_key = runs.run_key ORDER BY g.generation DESC LIMIT 1) AS final_fd_fh
FROM runs""",
    """CREATE VIEW v_generations AS
SELECT g.run_key, r.arm, r.damage, g.generation, g.best, g.mean, g.median, g.worst,
       g.std, """
    + ", ".join(f"json_extract(g.extra, '$.{c}') AS {c}" for c in FIDELITY_STAT_COLUMNS)
    + """, json_extract(g.extra, '$.fd_fh') AS fd_fh, g.diversity, g.requested,
       g.simulated, json_extract(g.extra, '$.confirmed') AS confirmed,
       json_extract(g.extra, '$.confirmation_trials') AS confirmation_trials,
       json_extract(g.extra, '$.stopped') AS stopped, g.invalid,
       CAST(g.invalid AS REAL) / max(1, (SELECT count(*) FROM individuals i
           WHERE i.run_key = g.run_key AND i.generation = g.generation)) AS invalid_share,
       coalesce(json_extract(g.extra, '$.usage.choices'),
                json_extract(g.extra, '$.grammar.choices')) AS usage_choices,
       coalesce(json_extract(g.extra, '$.usage.unseen_context'),
                json_extract(g.extra, '$.grammar.unseen_context')) AS usage_unseen_context,
       coalesce(json_extract(g.extra, '$.usage.zero_mass'),
                json_extract(g.extra, '$.grammar.zero_mass')) AS usage_zero_mass,
       coalesce(json_extract(g.extra, '$.usage.uniform'),
                json_extract(g.extra, '$.grammar.uniform')) AS usage_uniform,
       g.size_h_mean, g.size_h_max, g.depth_h_mean, g.depth_h_max, g.size_v_mean,
       g.size_v_max, g.depth_v_mean, g.depth_v_max, g.cpu_s, g.wall_s
FROM generations g JOIN v_runs r USING (run_key)""",
    """CREATE VIEW v_individuals AS
SELECT i.run_key, r.arm, r.damage, i.generation, i.idx,
       """
    + _current_origin_sql("i.origin")
    + """ AS origin, i.parent_a,
       i.parent_b, coalesce(i.mutated_expression, '') AS mutated_expression, i.mutated_node,
       i.fitness, i.fidelity, i.valid,
       i.reason, i.direction_deg, i.displacement_m, i.size_h, i.depth_h, i.size_v, i.depth_v,
       i.tables_hash,
       i.genotype_xml
FROM individuals i JOIN v_runs r USING (run_key)""",
    """CREATE VIEW v_trials AS
SELECT t.run_key, r.arm, r.damage, t.generation, t.fidelity, t.tables_hash, t.fitness,
       t.valid, t.reason, t.direction_deg, t.displacement_m, t.dx, t.dy, t.cpu_s
FROM trials t JOIN v_runs r USING (run_key)""",
)
VIEW_NAMES = ("v_runs", "v_generations", "v_individuals", "v_trials")


class Store:
    """An experiment's SQLite database; ``readonly`` for commands that only read."""

    def __init__(self, path: Path, readonly: bool = False) -> None:
        self.path = path
        self.readonly = readonly
        self._lock = threading.RLock()
        try:
            if readonly:
                self._db = _connect_readonly(path)
            else:
                self._db = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
                self._db.execute("PRAGMA journal_mode=WAL")
                # a committed generation survives power loss
                self._db.execute("PRAGMA synchronous=FULL")
                self._db.executescript(SCHEMA)
                self._read_columns()
                self._add_missing_columns()
            self._read_columns()
        except sqlite3.Error as exc:
            if _disk_full(exc, path):
                raise StoreError(sqlite_error_text(exc, path)) from None
            raise StoreError(f"cannot open the results store {path}: {exc}") from None

    def _read_columns(self) -> None:
        self._columns = {
            table: {row[1] for row in self._db.execute(f"PRAGMA table_info({table})")}
            for table in ("generations", "individuals", "trials")
        }

    def _add_missing_columns(self) -> None:
        """Give the tables every column of this schema (a no-op on a current store)."""
        with self._transaction():
            self._db.execute(TRIALS_SCHEMA)  # before its columns are added (schema 1)
            self._columns["trials"] = {
                row[1] for row in self._db.execute("PRAGMA table_info(trials)")
            }
            for table, renamed in RENAMED_COLUMNS.items():
                have = {row[1] for row in self._db.execute(f"PRAGMA table_info({table})")}
                for new, old in renamed.items():
                    if old in have and new not in have:
                        self._db.execute(f"ALTER TABLE {table} RENAME COLUMN {old} TO {new}")
            for table, columns in ADDED_COLUMNS.items():
                for name, decl in columns:
                    if name not in self._columns[table]:
                        self._db.execute(f"ALTER TABLE {table} ADD COLUMN {name} {decl}")
            if not self.has_views():
                for name in VIEW_NAMES:
                    self._db.execute(f"DROP VIEW IF EXISTS {name}")
                for view in VIEWS:
                    self._db.execute(view)

    @classmethod
    def open(cls, directory: Path, readonly: bool = False, check: bool = False) -> Store:
        """The store of an experiment directory; nothing is written unless ``readonly`` is
        False, and never before the file has proved to be a store of a known schema.
        ``check`` also runs SQLite's integrity check (before resuming, say)."""
        path = directory / DB_NAME
        if not path.is_file():
            raise StoreError(f"{directory} holds no experiment (no {DB_NAME})")
        probe = cls(path, readonly=True)
        try:
            version = probe.schema_version()
            if check and (problem := probe.integrity_problem()) is not None:
                raise StoreError(
                    f"the results store {path} is damaged (integrity check: {problem}); "
                    "restore it from a backup or start the experiment again"
                )
        except BaseException:
            probe.close()
            raise
        if readonly:
            return probe
        probe.close()
        store = cls(path)
        if version != SCHEMA_VERSION:
            # Opening for writing added the new columns (nothing is lost); say so.
            store.set_meta({"schema_version": str(SCHEMA_VERSION), "migrated_from": str(version)})
        return store

    def schema_version(self) -> int:
        """The schema of this store; StoreError for a file that is no snakegp store."""
        tables = {r[0] for r in self._fetch("SELECT name FROM sqlite_master WHERE type='table'")}
        if "meta" not in tables or "runs" not in tables:
            raise StoreError(f"{self.path} is not a snakegp results store (no meta or runs table)")
        version = self.meta("schema_version")
        if version not in {str(schema.number) for schema in STORE_SCHEMAS}:
            raise StoreError(
                f"{self.path}: store schema {version!r}, this snakegp reads 1..{SCHEMA_VERSION}"
            )
        return int(version)

    def close(self) -> None:
        """Close the connection; everything committed is already on disk."""
        with self._lock:
            self._db.close()

    def moved(self, move: Callable[[], Path]) -> None:
        """Run ``move()`` (which renames the store's directory and returns the store's
        new path) with the connection closed, then reopen it there; every other use of
        the store waits meanwhile (it holds the store's lock). A failed move reopens
        the store where it was."""
        with self._lock:
            self._db.close()
            try:
                self.path = move()
            finally:
                self._db = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False)
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=FULL")

    # -- meta -------------------------------------------------------------------------
    def set_meta(self, items: dict[str, str]) -> None:
        """Set these keys of the store's meta table (replacing their values), in one transaction."""
        with self._transaction():
            self._db.executemany(
                "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", items.items()
            )

    def meta(self, key: str) -> str | None:
        """One value of the meta table, None when the key is not there."""
        rows = self._fetch("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0][0] if rows else None

    # -- runs -------------------------------------------------------------------------
    def ensure_run(self, run_key: str, ordinal: int, spec: dict[str, Any]) -> None:
        """Record a run as started; a run already there (a resume) is left as it is."""
        with self._transaction():
            self._db.execute(
                "INSERT OR IGNORE INTO runs (run_key, ordinal, spec) VALUES (?, ?, ?)",
                (run_key, ordinal, json.dumps(spec, sort_keys=True)),
            )

    def finish_run(
        self,
        run_key: str,
        termination: str,
        best_fitness: float,
        best_generation: int,
        best_index: int,
        last_generation: int,
        result: dict[str, Any],
    ) -> None:
        """Mark a run finished, with why it ended, its best and its outcome (``result``)."""
        with self._transaction():
            self._db.execute(
                "UPDATE runs SET status = 'finished', termination = ?, best_fitness = ?, "
                "best_generation = ?, best_index = ?, last_generation = ?, result = ? "
                "WHERE run_key = ?",
                (
                    termination,
                    best_fitness,
                    best_generation,
                    best_index,
                    last_generation,
                    json.dumps(result, sort_keys=True),
                    run_key,
                ),
            )

    def runs(self) -> list[RunRecord]:
        """Every run, in run order; a spec written before schema 3 with today's names
        (the arm, the champions' count: :data:`snakebot.migrations.STORED_NAMES`)."""
        rows = self._rows("SELECT * FROM runs ORDER BY ordinal")
        return [
            RunRecord(
                key=r["run_key"],
                ordinal=r["ordinal"],
                spec=current_names(json.loads(r["spec"]), "spec"),
                status=r["status"],
                termination=r["termination"],
                best_fitness=r["best_fitness"],
                best_generation=r["best_generation"],
                best_index=r["best_index"],
                # a store of schema 3 and before opened only to be read: the old name
                last_generation=r.get("last_generation", r.get("generations")),
                result=json.loads(r["result"]) if r["result"] else {},
            )
            for r in rows
        ]

    def finished_runs(self) -> list[RunRecord]:
        """The runs whose best-of-run files are written, in run order."""
        return [r for r in self.runs() if r.finished]

    # -- generations ------------------------------------------------------------------
    def commit_generation(
        self,
        run_key: str,
        record: GenerationRecord,
        individuals: Sequence[IndividualRecord],
        trials: Sequence[TrialRecord] = (),
    ) -> None:
        """Write one generation, all its individuals and the fitnesses it measured,
        atomically."""
        sizes = record.sizes or {}
        gen_row = {
            "run_key": run_key,
            "generation": record.generation,
            "best": record.best,
            "mean": record.mean,
            "median": record.median,
            "worst": record.worst,
            "diversity": record.diversity,
            "requested": record.requested,
            "simulated": record.simulated,
            "invalid": record.invalid,
            "wall_s": record.wall_s,
            "rng_state": json.dumps(record.rng_state, sort_keys=True),
            "extra": json.dumps(record.extra, sort_keys=True),
            "std": record.std,
            "cpu_s": record.cpu_s,
            **{k: sizes.get(k) for k in SIZE_COLUMNS},
        }
        ind_rows = [_individual_row(run_key, record.generation, i) for i in individuals]
        with self._transaction():
            _insert(self._db, "generations", [gen_row])
            _insert(self._db, "individuals", ind_rows)
            _insert(self._db, "trials", [{"run_key": run_key, **asdict(t)} for t in trials])

    def generations(self, run_key: str) -> list[GenerationRecord]:
        """A run's logbook lines, in generation order; an ``extra`` written before
        schema 3 with today's names (the usage counts)."""
        rows = self._rows(
            "SELECT * FROM generations WHERE run_key = ? ORDER BY generation", (run_key,)
        )
        return [
            GenerationRecord(
                generation=r["generation"],
                best=r["best"],
                mean=r["mean"],
                median=r["median"],
                worst=r["worst"],
                diversity=r["diversity"],
                requested=r["requested"],
                simulated=r["simulated"],
                invalid=r["invalid"],
                wall_s=r["wall_s"],
                rng_state=json.loads(r["rng_state"]),
                extra=current_names(json.loads(r["extra"]), "extra"),
                std=r.get("std"),
                cpu_s=r.get("cpu_s") or 0.0,
                sizes={k: r[k] for k in SIZE_COLUMNS if r.get(k) is not None} or None,
            )
            for r in rows
        ]

    def individuals(
        self, run_key: str, generation: int | None = None
    ) -> list[tuple[int, IndividualRecord]]:
        """(generation, record) pairs of one run, or of one of its generations."""
        query = "SELECT * FROM individuals WHERE run_key = ?"
        args: tuple[Any, ...] = (run_key,)
        if generation is not None:
            query += " AND generation = ?"
            args += (generation,)
        rows = self._rows(query + " ORDER BY generation, idx", args)
        return [(r["generation"], _individual(r)) for r in rows]

    def trials(self, run_key: str) -> list[TrialRecord]:
        """Every fitness measured for a run (empty for a store of schema 1)."""
        if not self._columns["trials"]:
            return []
        rows = self._rows(
            "SELECT * FROM trials WHERE run_key = ? ORDER BY generation, fidelity, tables_hash",
            (run_key,),
        )
        return [
            TrialRecord(
                fidelity=r["fidelity"],
                tables_hash=r["tables_hash"],
                generation=r["generation"],
                fitness=r["fitness"],
                valid=bool(r["valid"]),
                reason=r["reason"],
                displacement_m=r["displacement_m"],
                direction_deg=r["direction_deg"],
                cpu_s=r["cpu_s"],
                dx=r.get("dx"),
                dy=r.get("dy"),
            )
            for r in rows
        ]

    def has_views(self) -> bool:
        """Whether the store has the SQL views of this version (:data:`VIEWS`), as made."""
        rows = self._fetch("SELECT sql FROM sqlite_master WHERE type = 'view'")
        return set(VIEWS) <= {r[0] for r in rows}

    @contextmanager
    def snapshot(self) -> Iterator[None]:
        """One read transaction: every query inside sees the same committed state,
        whatever a running experiment commits meanwhile (WAL keeps it)."""
        with self._lock, self._sqlite_errors():
            self._db.execute("BEGIN")
            try:
                yield
            finally:
                self._db.execute("COMMIT")

    def population_sizes(self) -> dict[tuple[str, int], int]:
        """How many individuals each (run, generation) holds."""
        rows = self._fetch(
            "SELECT run_key, generation, count(*) FROM individuals GROUP BY run_key, generation"
        )
        return {(r[0], int(r[1])): int(r[2]) for r in rows}

    def counts(self) -> tuple[int, int]:
        """Evaluations requested and simulated over the whole experiment."""
        (row,) = self._fetch(
            "SELECT COALESCE(SUM(requested), 0), COALESCE(SUM(simulated), 0) FROM generations"
        )
        return int(row[0]), int(row[1])

    def integrity_problem(self) -> str | None:
        """None if SQLite's integrity check passes, else its first complaint."""
        rows = self._fetch("PRAGMA integrity_check(1)")
        first = rows[0][0] if rows else "no answer"
        return None if first == "ok" else str(first)

    # -- helpers ----------------------------------------------------------------------
    def _fetch(self, query: str, args: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
        with self._lock, self._sqlite_errors():
            return self._db.execute(query, args).fetchall()

    def _rows(self, query: str, args: tuple[Any, ...] = ()) -> list[dict[str, Any]]:
        """Rows as dicts by column name (a store of schema 1 lacks the newer columns)."""
        with self._lock, self._sqlite_errors():
            cursor = self._db.execute(query, args)
            names = [d[0] for d in cursor.description]
            return [dict(zip(names, row, strict=True)) for row in cursor.fetchall()]

    @contextmanager
    def _transaction(self) -> Iterator[None]:
        """BEGIN IMMEDIATE ... COMMIT (ROLLBACK on error), holding the store's lock."""
        with self._lock, self._sqlite_errors():
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    @contextmanager
    def _sqlite_errors(self) -> Iterator[None]:
        """SQLite's errors as one line naming the store (a damaged file, a full disk)."""
        try:
            yield
        except sqlite3.Error as exc:
            raise StoreError(sqlite_error_text(exc, self.path)) from None


def _connect_readonly(path: Path) -> sqlite3.Connection:
    """A connection that cannot write; on a read-only medium, one that assumes the file
    does not change (SQLite cannot create its WAL index there).

    Where the file may be written, it is opened for writing with ``query_only`` on:
    SQLite then removes the ``-wal`` and ``-shm`` files when its last connection closes,
    which a ``mode=ro`` connection cannot do (a report would leave them behind). No
    statement can write through it, and a writer's open WAL is never touched (only the
    last connection removes it). Being that last connection, it checkpoints a WAL a
    crashed writer left into ``store.sqlite`` first: the file's bytes may change, its
    contents do not (only committed transactions are in a WAL)."""
    uri = path.resolve().as_uri()
    if os.access(path, os.W_OK) and os.access(path.parent, os.W_OK):
        try:
            db = sqlite3.connect(
                f"{uri}?mode=rw", uri=True, isolation_level=None, check_same_thread=False
            )
            db.execute("PRAGMA query_only=ON")
            db.execute("SELECT count(*) FROM sqlite_master").fetchall()
            return db
        except sqlite3.OperationalError:
            pass  # locked in a way that refuses a writer's open: read as before
    try:
        db = sqlite3.connect(
            f"{uri}?mode=ro", uri=True, isolation_level=None, check_same_thread=False
        )
        db.execute("SELECT count(*) FROM sqlite_master").fetchall()
        return db
    except sqlite3.OperationalError:
        db = sqlite3.connect(
            f"{uri}?mode=ro&immutable=1", uri=True, isolation_level=None, check_same_thread=False
        )
        db.execute("SELECT count(*) FROM sqlite_master").fetchall()
        return db


#: Below this free space, SQLite's "disk I/O error" is a full disk (its WAL index and
#: journal writes fail as I/O errors, not as SQLITE_FULL).
NEARLY_FULL_BYTES = 1 << 20


def _disk_full(exc: sqlite3.Error, path: Path) -> bool:
    text = str(exc)
    if "disk is full" in text or "SQLITE_FULL" in text:
        return True
    if "disk I/O error" not in text:
        return False
    try:
        fs = os.statvfs(path.parent)
    except OSError:
        return False
    return fs.f_bavail * fs.f_frsize < NEARLY_FULL_BYTES


def sqlite_error_text(exc: sqlite3.Error, path: Path) -> str:
    """What went wrong with the store at ``path``, in words for the user: a full disk,
    a damaged file, a read-only one, or SQLite's own message."""
    text = str(exc)
    if _disk_full(exc, path):
        return str(OutputError.of(OSError(errno.ENOSPC, "No space left on device"), path))
    if isinstance(exc, sqlite3.DatabaseError) and (
        "malformed" in text or "not a database" in text or "disk I/O" in text
    ):
        return f"the results store {path} is damaged ({text})"
    if "readonly" in text or "read-only" in text:
        return f"the results store {path} is read-only ({text})"
    return f"the results store {path}: {text}"


def _insert(db: sqlite3.Connection, table: str, rows: Sequence[dict[str, Any]]) -> None:
    if not rows:
        return
    names = list(rows[0])
    db.executemany(
        f"INSERT INTO {table} ({', '.join(names)}) VALUES ({', '.join('?' * len(names))})",
        [tuple(row[n] for n in names) for row in rows],
    )


def _individual_row(run_key: str, generation: int, i: IndividualRecord) -> dict[str, Any]:
    shape = i.shape
    parents = list(i.parents) + [None, None]
    return {
        "run_key": run_key,
        "generation": generation,
        "idx": i.idx,
        "origin": i.origin,
        "genotype_xml": i.genotype_xml,
        "tables_hash": i.tables_hash,
        "fitness": i.fitness,
        "valid": int(i.valid),
        "reason": i.reason,
        "direction_deg": i.direction_deg,
        "displacement_m": i.displacement_m,
        "fidelity": i.fidelity,
        "parent_a": parents[0],
        "parent_b": parents[1],
        "mutated_expression": i.mutated[0] if i.mutated else None,
        "mutated_node": i.mutated[1] if i.mutated else None,
        "size_h": shape.size_h if shape else None,
        "depth_h": shape.depth_h if shape else None,
        "size_v": shape.size_v if shape else None,
        "depth_v": shape.depth_v if shape else None,
    }


def _individual(r: dict[str, Any]) -> IndividualRecord:
    shape = None
    if r.get("size_h") is not None:
        shape = TreeShape(r["size_h"], r["depth_h"], r["size_v"], r["depth_v"])
    return IndividualRecord(
        idx=r["idx"],
        origin=current_value(r["origin"], "origin"),
        genotype_xml=r["genotype_xml"],
        tables_hash=r["tables_hash"],
        fitness=r["fitness"],
        valid=bool(r["valid"]),
        reason=r["reason"],
        displacement_m=r["displacement_m"],
        direction_deg=r["direction_deg"],
        fidelity=r.get("fidelity") or SCHEMA_1_FIDELITY,
        parents=tuple(p for p in (r.get("parent_a"), r.get("parent_b")) if p is not None),
        shape=shape,
        mutated=(
            (r["mutated_expression"], r["mutated_node"])
            if r.get("mutated_expression") is not None
            else None
        ),
    )
