"""The results store of an experiment directory: one SQLite file in WAL mode.

Every generation of every run is written in one transaction (its statistics
and all its individuals), so an interrupted experiment resumes from the last
committed generation. The store knows records only: no GP, no physics.
Runs of a sweep proceed concurrently in threads of one process, so every
access goes through one lock.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from snakebot.errors import StoreError

SCHEMA_VERSION = 1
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
    generations INTEGER,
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


@dataclass(frozen=True)
class IndividualRecord:
    idx: int
    origin: str  # init | seed | elite | copy | crossover | mutation
    genotype_xml: str
    tables_hash: str
    fitness: float
    valid: bool
    reason: str
    direction_deg: float
    displacement_m: float


@dataclass(frozen=True)
class GenerationRecord:
    generation: int
    best: float
    mean: float
    median: float
    worst: float
    diversity: float
    requested: int
    simulated: int
    invalid: int
    wall_s: float
    rng_state: dict[str, Any]
    extra: dict[str, Any]


class Store:
    """An experiment's SQLite database."""

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            self._db = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open the results store {path}: {exc}") from None
        self._lock = threading.RLock()
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")  # a committed generation survives power loss
        self._db.executescript(SCHEMA)

    @classmethod
    def open(cls, directory: Path) -> Store:
        path = directory / DB_NAME
        if not path.is_file():
            raise StoreError(f"{directory} holds no experiment (no {DB_NAME})")
        store = cls(path)
        version = store.meta("schema_version")
        if version != str(SCHEMA_VERSION):
            raise StoreError(
                f"{path}: store schema {version!r}, this snakegp reads {SCHEMA_VERSION}"
            )
        return store

    def close(self) -> None:
        with self._lock:
            self._db.close()

    # -- meta -------------------------------------------------------------------------
    def set_meta(self, items: dict[str, str]) -> None:
        with self._transaction():
            self._db.executemany(
                "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", items.items()
            )

    def meta(self, key: str) -> str | None:
        rows = self._fetch("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0][0] if rows else None

    # -- runs -------------------------------------------------------------------------
    def ensure_run(self, run_key: str, ordinal: int, spec: dict[str, Any]) -> None:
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
        generations: int,
        result: dict[str, Any],
    ) -> None:
        with self._transaction():
            self._db.execute(
                "UPDATE runs SET status = 'finished', termination = ?, best_fitness = ?, "
                "best_generation = ?, best_index = ?, generations = ?, result = ? "
                "WHERE run_key = ?",
                (
                    termination,
                    best_fitness,
                    best_generation,
                    best_index,
                    generations,
                    json.dumps(result, sort_keys=True),
                    run_key,
                ),
            )

    def runs(self) -> list[dict[str, Any]]:
        rows = self._fetch(
            "SELECT run_key, ordinal, spec, status, termination, best_fitness, best_generation, "
            "best_index, generations, result FROM runs ORDER BY ordinal"
        )
        names = [
            "run_key",
            "ordinal",
            "spec",
            "status",
            "termination",
            "best_fitness",
            "best_generation",
            "best_index",
            "generations",
            "result",
        ]
        out = []
        for row in rows:
            item = dict(zip(names, row, strict=True))
            item["spec"] = json.loads(item["spec"])
            item["result"] = json.loads(item["result"]) if item["result"] else None
            out.append(item)
        return out

    # -- generations ------------------------------------------------------------------
    def commit_generation(
        self, run_key: str, record: GenerationRecord, individuals: Sequence[IndividualRecord]
    ) -> None:
        """Write one generation and all its individuals atomically."""
        with self._transaction():
            self._db.execute(
                "INSERT INTO generations (run_key, generation, best, mean, median, worst, "
                "diversity, requested, simulated, invalid, wall_s, rng_state, extra) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    run_key,
                    record.generation,
                    record.best,
                    record.mean,
                    record.median,
                    record.worst,
                    record.diversity,
                    record.requested,
                    record.simulated,
                    record.invalid,
                    record.wall_s,
                    json.dumps(record.rng_state, sort_keys=True),
                    json.dumps(record.extra, sort_keys=True),
                ),
            )
            self._db.executemany(
                "INSERT INTO individuals (run_key, generation, idx, origin, genotype_xml, "
                "tables_hash, fitness, valid, reason, direction_deg, displacement_m) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        run_key,
                        record.generation,
                        i.idx,
                        i.origin,
                        i.genotype_xml,
                        i.tables_hash,
                        i.fitness,
                        int(i.valid),
                        i.reason,
                        i.direction_deg,
                        i.displacement_m,
                    )
                    for i in individuals
                ],
            )

    def generations(self, run_key: str) -> list[GenerationRecord]:
        rows = self._fetch(
            "SELECT generation, best, mean, median, worst, diversity, requested, simulated, "
            "invalid, wall_s, rng_state, extra FROM generations WHERE run_key = ? "
            "ORDER BY generation",
            (run_key,),
        )
        return [
            GenerationRecord(
                generation=r[0],
                best=r[1],
                mean=r[2],
                median=r[3],
                worst=r[4],
                diversity=r[5],
                requested=r[6],
                simulated=r[7],
                invalid=r[8],
                wall_s=r[9],
                rng_state=json.loads(r[10]),
                extra=json.loads(r[11]),
            )  # fmt: skip
            for r in rows
        ]

    def individuals(
        self, run_key: str, generation: int | None = None
    ) -> list[tuple[int, IndividualRecord]]:
        """(generation, record) pairs of one run, or of one of its generations."""
        query = (
            "SELECT generation, idx, origin, genotype_xml, tables_hash, fitness, valid, "
            "reason, direction_deg, displacement_m FROM individuals WHERE run_key = ?"
        )
        args: tuple[Any, ...] = (run_key,)
        if generation is not None:
            query += " AND generation = ?"
            args += (generation,)
        rows = self._fetch(query + " ORDER BY generation, idx", args)
        return [
            (r[0], IndividualRecord(r[1], r[2], r[3], r[4], r[5], bool(r[6]), r[7], r[8], r[9]))
            for r in rows
        ]

    def counts(self) -> tuple[int, int]:
        """Evaluations requested and simulated over the whole experiment."""
        (row,) = self._fetch(
            "SELECT COALESCE(SUM(requested), 0), COALESCE(SUM(simulated), 0) FROM generations"
        )
        return int(row[0]), int(row[1])

    # -- helpers ----------------------------------------------------------------------
    def _fetch(self, query: str, args: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
        with self._lock:
            return self._db.execute(query, args).fetchall()

    def _transaction(self) -> _Transaction:
        return _Transaction(self._db, self._lock)


class _Transaction:
    """BEGIN IMMEDIATE ... COMMIT (ROLLBACK on error), holding the store's lock."""

    def __init__(self, db: sqlite3.Connection, lock: threading.RLock) -> None:
        self._db = db
        self._lock = lock

    def __enter__(self) -> None:
        self._lock.acquire()
        try:
            self._db.execute("BEGIN IMMEDIATE")
        except BaseException:
            self._lock.release()
            raise

    def __exit__(self, exc_type: object, *rest: object) -> None:
        try:
            self._db.execute("COMMIT" if exc_type is None else "ROLLBACK")
        finally:
            self._lock.release()


def write_atomic(path: Path, text: str) -> None:
    """Write a file so that readers see the old or the new content, never half."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def dump_json(data: Any) -> str:
    return json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n"


def _json_default(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Iterable):
        return list(value)
    raise TypeError(f"not JSON serialisable: {value!r}")
