"""An experiment directory: config, manifest, store, genotype files, summary, figures.

DIR/config.yaml        the effective config
DIR/manifest.json      versions, git commit, host, seed, random streams, physics, times
DIR/store.sqlite       runs, generations, individuals (snakebot.store)
DIR/best/RUN.xml|.sexp best-of-run genotypes, RUN.npz their recorded trials
DIR/figures/           PNG and SVG
DIR/summary.json       for scripts
DIR/grammar.bnf        the grammar file the experiment was made with (a copy; its store
                       keeps the text too), when it is not the packaged one
DIR/operators/         a copy of the module of each operator the config names
                       (package.module:function); its store keeps the file and digest
"""

from __future__ import annotations

import datetime as dt
import fcntl
import hashlib
import io
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import threading
import zipfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import snakebot
from snakebot.config import (
    ExperimentConfig,
    dump_yaml,
    load_config,
    load_experiment_config,
    resolve_paths,
    to_mapping,
)
from snakebot.errors import ConfigError, OutputError, SnakegpError, StoreError
from snakebot.migrations import UNVERSIONED_CONFIG, current_names
from snakebot.physics import physics_settings
from snakebot.reading import read_bytes, read_text
from snakebot.store.database import DB_NAME, SCHEMA_VERSION, Store
from snakebot.store.files import (
    aside,
    dump_json,
    make_aside,
    recover_siblings,
    swap_in,
    write_atomic,
    write_with,
)
from snakebot.store.interruption import Interruption

CONFIG_NAME = "config.yaml"
MANIFEST_NAME = "manifest.json"
SUMMARY_NAME = "summary.json"
LOCK_NAME = ".snakegp.lock"
#: The experiment's copy of its grammar file (its config.yaml names it, relative to it).
GRAMMAR_NAME = "grammar.bnf"
#: The store's meta keys of that grammar: its text, its file's name, its digest.
GRAMMAR_META = ("bnf", "bnf_name", "bnf_sha256")
#: The store's meta key of the operators a config names: config key -> name, module
#: file and sha256 of its source (JSON), what a resume compares.
OPERATORS_META = "operators"
#: The directory of the copies of those modules.
OPERATORS_DIR = "operators"
#: The store while it is created (renamed to store.sqlite once it holds its meta).
NEW_DB_NAME = f".{DB_NAME}.new"
#: What a creation killed before its store existed can leave (a rerun removes it).
HALF_CREATED = frozenset(
    {
        CONFIG_NAME,
        f".{CONFIG_NAME}.tmp",
        GRAMMAR_NAME,
        f".{GRAMMAR_NAME}.tmp",
        NEW_DB_NAME,
        f"{NEW_DB_NAME}-wal",
        f"{NEW_DB_NAME}-shm",
        f"{NEW_DB_NAME}-journal",
    }
)


def default_out(command: str) -> Path:
    """Where a command writes when no ``--out`` is given: ``runs/COMMAND-YYYYmmdd-HHMMSS``."""
    return Path("runs") / f"{command}-{dt.datetime.now().strftime('%Y%m%d-%H%M%S')}"


def git_commit() -> str:
    """The commit of the source tree snakebot was built from, if it is a git checkout."""
    source = Path(snakebot.__file__).resolve().parent.parent
    try:
        out = subprocess.run(
            ["git", "-C", str(source), "rev-parse", "HEAD"],
            check=True,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(source), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        return out + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def now() -> str:
    """The time now, in UTC, as the manifest writes it (ISO 8601, to the second)."""
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


#: What snakegp writes into an experiment directory; --force removes nothing else.
OWN_NAMES = frozenset(
    {
        CONFIG_NAME,
        MANIFEST_NAME,
        SUMMARY_NAME,
        DB_NAME,
        f"{DB_NAME}-wal",
        f"{DB_NAME}-shm",
        f"{DB_NAME}-journal",
        LOCK_NAME,
        "best",
        "figures",
        "animations",
        "grammar.json",
        "grammar.csv",
        "recovery.csv",
        "recovery.md",
        "programs.md",
        "report.html",
        "gait-analysis.json",
        "export",
        OPERATORS_DIR,
        *HALF_CREATED,
    }
)


def check_apart(source: Path, out: Path, source_option: str) -> None:
    """Refuse an --out that is, holds or lies inside the experiment a command reads:
    writing it (with --force, replacing it) would destroy what it reads."""
    a, b = source.resolve(), out.resolve()
    if a == b or a.is_relative_to(b) or b.is_relative_to(a):
        raise StoreError(
            f"--out {out} and {source_option} {source} overlap: write the new experiment "
            f"outside {source} (and not around it)"
        )


@dataclass(frozen=True)
class GrammarCopy:
    """The grammar file an experiment is made with, as its store keeps it: the text, the
    name of the file it came from and the digest of its rules (what a resume compares)."""

    name: str
    text: str
    digest: str


def experiment_config_yaml(config: ExperimentConfig) -> str:
    """The config as an experiment directory keeps it: a grammar file is named by the
    experiment's own copy (``grammar.bnf``, relative to config.yaml), so the directory
    is whole without the file it came from."""
    if config.grammar_file:
        config = replace(config, grammar_file=GRAMMAR_NAME)
    return dump_yaml(config)


@dataclass
class ExperimentDir:
    """Opens or creates an experiment directory, refusing to mix two experiments.

    A directory being written is locked (``.snakegp.lock``, an exclusive
    ``flock`` held while this object lives), so two commands cannot write one
    experiment at once.
    """

    path: Path
    kind: str  # "evolve" | "adapt"
    store: Store
    resumed: bool = False
    lock: DirectoryLock | None = None
    #: With --force: the experiment this one replaces once it has committed a
    #: generation (:meth:`settle`), and that directory's lock; until then this one is
    #: built aside and the old one stays whole.
    replaces: tuple[Path, DirectoryLock] | None = None
    #: Whether this command made the experiment (a failure before its first commit
    #: removes it: :meth:`abandon`) and whether it made the directory too.
    created: bool = False
    made_directory: bool = False
    #: The clean-up context of the command replacing an experiment (--force), told
    #: when the new one is swapped in: from then on Ctrl-C keeps it.
    interruption: Interruption | None = None

    @classmethod
    def create(
        cls,
        path: Path,
        kind: str,
        config_yaml: str,
        resume: bool,
        force: bool,
        grammar: GrammarCopy | None = None,
        operators: dict[str, dict[str, Any]] | None = None,
        interruption: Interruption | None = None,
    ) -> ExperimentDir:
        """A new experiment in ``path`` (with ``force``, in place of the one there), or
        with ``resume`` the one there, after checking it is the same experiment (its
        config and, with ``grammar``, the digest of its grammar file; None: the
        packaged grammar, of which nothing is stored; and the digests of the
        ``operators`` the config names: key -> name, file, sha256, text).

        Replacing builds the new experiment aside and swaps it in once it has
        committed its first generation (:meth:`settle`), so a failure or Ctrl-C
        before that leaves the old experiment whole; ``interruption``, the command's
        clean-up context, is told when the swap is done."""
        path = path.resolve() if path.is_symlink() else path  # replace where it points
        recover_siblings(path)
        if (path / DB_NAME).exists():
            if resume:
                return cls._resume(path, kind, config_yaml, grammar, operators)
            if not force:
                raise StoreError(
                    f"{path} already holds an experiment: use --resume to continue it or "
                    "--force to replace it"
                )
            return cls._replace(path, kind, config_yaml, grammar, operators, interruption)
        if resume:
            raise StoreError(f"{path} holds no experiment to resume")
        if path.exists() and not path.is_dir():
            raise StoreError(f"{path} is a file, not an experiment directory")
        made = not path.exists()
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create {path}: {exc.strerror}") from None
        if any(p.name not in HALF_CREATED | {LOCK_NAME} for p in path.iterdir()):
            raise StoreError(f"{path} is not empty and is not an experiment directory")
        lock = DirectoryLock.take(path)
        try:
            left = [p for p in path.iterdir() if p.name != LOCK_NAME]
            if any(p.name not in HALF_CREATED for p in left):  # appeared meanwhile
                raise StoreError(f"{path} is not empty and is not an experiment directory")
            for leftover in left:  # a creation killed before its store existed
                leftover.unlink()
            exp = cls._fill(path, kind, config_yaml, grammar, operators)
        except BaseException:
            lock.release()
            raise
        exp.lock, exp.created, exp.made_directory = lock, True, made
        return exp

    @classmethod
    def _fill(
        cls,
        path: Path,
        kind: str,
        config_yaml: str,
        grammar: GrammarCopy | None = None,
        operators: dict[str, dict[str, Any]] | None = None,
    ) -> ExperimentDir:
        """Write the config (and the grammar's copy) and the store; the store is built
        under another name and renamed, so a kill leaves a whole store (with its kind,
        config and grammar) or none."""
        write_atomic(path / CONFIG_NAME, config_yaml)
        kept: dict[str, str] = {}
        if grammar is not None:
            write_atomic(path / GRAMMAR_NAME, grammar.text)
            kept = dict(
                zip(GRAMMAR_META, (grammar.text, grammar.name, grammar.digest), strict=True)
            )
        if operators:
            kept[OPERATORS_META] = json.dumps(operators, sort_keys=True)
        building = path / NEW_DB_NAME
        for suffix in ("", "-wal", "-shm", "-journal"):
            Path(f"{building}{suffix}").unlink(missing_ok=True)
        store = Store(building)
        try:
            store.set_meta(
                {"kind": kind, "schema_version": str(SCHEMA_VERSION), "config": config_yaml, **kept}
            )
        finally:
            store.close()
        try:
            building.replace(path / DB_NAME)
        except OSError as exc:
            raise OutputError.of(exc, path / DB_NAME) from None
        write_operator_copies(path, operators)
        return cls(path, kind, Store(path / DB_NAME))

    @classmethod
    def _resume(
        cls,
        path: Path,
        kind: str,
        config_yaml: str,
        grammar: GrammarCopy | None = None,
        operators: dict[str, dict[str, Any]] | None = None,
    ) -> ExperimentDir:
        lock = DirectoryLock.take(path)
        store = Store.open(path, check=True)
        stored_kind = store.meta("kind")
        if stored_kind != kind:
            store.close()
            raise StoreError(f"{path} holds a '{stored_kind}' experiment, not '{kind}'")
        started = store.meta("config")
        if started is None:  # a store of schema 1 kept its config in config.yaml only
            started = _read_text(path / CONFIG_NAME, "config")
        difference = config_difference(started, config_yaml)
        if difference is not None:
            store.close()
            raise StoreError(
                f"{path}: {difference} differs from the config the experiment started with; "
                "resume without --config and without overrides other than --workers, "
                "--parallel-runs and --dask"
            )
        started_grammar = store.meta(GRAMMAR_META[2])
        if started_grammar != (grammar.digest if grammar is not None else None):
            kept = store.meta(GRAMMAR_META[1]) or "the packaged grammar"
            store.close()
            given = grammar.name if grammar is not None else "the packaged grammar"
            raise StoreError(
                f"{path}: the grammar file ({given}) is not the grammar the experiment "
                f"started with ({kept}, kept in its store): resume without --config and "
                "--grammar-file"
            )
        changed = operator_difference(store.meta(OPERATORS_META), operators or {})
        if changed is not None:
            store.close()
            lock.release()
            raise StoreError(f"{path}: {changed}; resume with the code it started with")
        if grammar is not None and _maybe_text(path / GRAMMAR_NAME) != store.meta("bnf"):
            write_atomic(path / GRAMMAR_NAME, store.meta("bnf") or "")  # put the copy back
        manifest_path = path / MANIFEST_NAME
        if manifest_path.is_file():
            manifest = _read_json(manifest_path)
            manifest.setdefault("resumed_at", []).append(now())
            write_atomic(manifest_path, dump_json(manifest))
        return cls(path, kind, store, resumed=True, lock=lock)

    @classmethod
    def _replace(
        cls,
        path: Path,
        kind: str,
        config_yaml: str,
        grammar: GrammarCopy | None = None,
        operators: dict[str, dict[str, Any]] | None = None,
        interruption: Interruption | None = None,
    ) -> ExperimentDir:
        lock = DirectoryLock.take(path)
        foreign = sorted(p.name for p in path.iterdir() if not own_name(p.name))
        if foreign:
            lock.release()
            raise StoreError(
                f"--force would delete files snakegp did not write in {path}: "
                f"{', '.join(foreign[:5])}{' ...' if len(foreign) > 5 else ''}; "
                "move them away first"
            )
        new_lock: DirectoryLock | None = None
        building: Path | None = None
        try:
            building = make_aside(path)
            new_lock = DirectoryLock.take(building)
            exp = cls._fill(building, kind, config_yaml, grammar, operators)
        except BaseException:
            if new_lock is not None:
                new_lock.release()
            if building is not None:
                shutil.rmtree(building, ignore_errors=True)
            lock.release()
            raise
        exp.lock, exp.replaces, exp.created = new_lock, (path, lock), True
        exp.interruption = interruption
        return exp

    def settle(self) -> None:
        """Called after every committed generation: the first one of an experiment that
        replaces another (--force) swaps it in, the old one moved aside and removed.
        A kill between the two renames is undone by the next command
        (:func:`~snakebot.store.files.recover_siblings`)."""
        with _SWAP:
            if self.replaces is None:
                return
            target, old_lock = self.replaces
            trash = aside(target, "old")  # where swap_in moves the old experiment

            def move() -> Path:
                swap_in(self.path, target)
                return target / DB_NAME

            try:
                self.store.moved(move)
            except OSError as exc:
                raise OutputError.of(exc, target) from None
            self.path, self.replaces = target, None
            if self.lock is not None:
                self.lock.path = target / LOCK_NAME
            old_lock.release()
            if self.interruption is not None:
                self.interruption.note_replaced(target)
            shutil.rmtree(trash, ignore_errors=True)

    def abandon(self) -> None:
        """After a failure (or Ctrl-C) of the command that made this experiment, before
        it committed a generation: remove what it made, so nothing half-made is left
        and an experiment it was to replace stays as it was. Anything committed, or
        an experiment this command did not make, is kept (it can be resumed)."""
        with _SWAP:
            if not self.created:
                return
            try:
                committed = self.store.counts() != (0, 0)
            except BaseException:  # noqa: B036 - a store that cannot say: keep it
                committed = True
            if committed and self.replaces is None:
                return
            self.store.close()
            if self.lock is not None:
                self.lock.release()
            if self.replaces is not None:
                self.replaces[1].release()
                self.replaces = None
                shutil.rmtree(self.path, ignore_errors=True)
            elif self.made_directory:
                shutil.rmtree(self.path, ignore_errors=True)
            else:  # a directory the user gave, empty: leave it empty
                for entry in self.path.iterdir():
                    if own_name(entry.name):
                        _remove(entry)
            self.created = False

    @classmethod
    def open(cls, path: Path, readonly: bool = True, check: bool = False) -> ExperimentDir:
        """An existing experiment, read-only unless ``readonly`` is False (then locked);
        ``check`` runs SQLite's integrity check first."""
        if not path.is_dir():
            what = "not a directory" if path.exists() else "no such experiment directory"
            raise StoreError(f"{path}: {what}")
        lock = None if readonly else DirectoryLock.take(path)
        store = Store.open(path, readonly=readonly, check=check)
        return cls(path, store.meta("kind") or "evolve", store, lock=lock)

    def config(self) -> ExperimentConfig:
        """The config the experiment runs with: its own config.yaml, which must be the
        one its store was made with (a store copied into another experiment's directory
        would be reported under that experiment's config); the store's when config.yaml
        is gone."""
        path = self.path / CONFIG_NAME
        started = self.store.meta("config")
        if started is None:  # a store of schema 1 kept its config in config.yaml only
            return load_experiment_config(path)
        if not path.is_file():
            return config_from_text(started, self.path)
        difference = config_difference(started, _read_text(path, "config"))
        if difference is not None:
            raise StoreError(
                f"{path} is not the config its store was made with ({difference} differs): "
                f"the store belongs to another experiment"
            )
        return load_experiment_config(path)

    def grammar_copy(self) -> GrammarCopy | None:
        """The grammar file the experiment was made with, from its store (None: the
        packaged grammar, as for every experiment made before grammar files)."""
        text, name, digest = (self.store.meta(key) for key in GRAMMAR_META)
        if text is None:
            return None
        return GrammarCopy(name or GRAMMAR_NAME, text, digest or "")

    def close(self) -> None:
        """Close the store and release the directory's lock (an experiment that was to
        replace another and committed nothing is removed: :meth:`abandon`)."""
        if self.replaces is not None:
            self.abandon()
            return
        self.store.close()
        if self.lock is not None:
            self.lock.release()

    def __enter__(self) -> ExperimentDir:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def write_text(self, name: str, text: str) -> Path:
        """Write ``name`` in the experiment directory whole (atomically); its path."""
        path = self.path / name
        write_atomic(path, text)
        return path

    def write_manifest(
        self,
        config: ExperimentConfig,
        random_streams: dict[str, Any],
        extra: dict[str, Any] | None = None,
    ) -> None:
        """Write manifest.json when the experiment starts (a resume keeps the first one):
        the versions, host, command, seed, each run's random stream (``random_streams``:
        run key -> entropy and spawn key) and physics it ran with, and ``extra``."""
        path = self.path / MANIFEST_NAME
        if path.exists():
            return
        manifest = {
            "kind": self.kind,
            "snakegp_version": snakebot.__version__,
            "git_commit": git_commit(),
            "ode_version": snakebot.ode_version(),
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "host": platform.node(),
            "platform": platform.platform(),
            "command": sys.argv,
            "seed": config.seed,
            "random_streams": random_streams,
            "physics": physics_settings(config.physics),
            "started_at": now(),
            **(extra or {}),
        }
        write_atomic(path, dump_json(manifest))

    def note_execution(self, execution: dict[str, Any]) -> None:
        """Append how this session computes (backend, workers) to the manifest."""
        path = self.path / MANIFEST_NAME
        manifest = _read_json(path)
        manifest.setdefault("execution", []).append({**execution, "at": now()})
        write_atomic(path, dump_json(manifest))

    def finish_manifest(self) -> None:
        """Add the time the experiment finished to manifest.json."""
        path = self.path / MANIFEST_NAME
        manifest = _read_json(path)
        manifest["finished_at"] = now()
        write_atomic(path, dump_json(manifest))

    def manifest(self) -> dict[str, Any]:
        """manifest.json ({} when it is missing or unreadable: it is informative only),
        one written before store schema 3 under today's names (``random_streams`` was
        ``seeds``, an adaptation's ``gstar`` was ``grammar``)."""
        try:
            return current_names(_read_json(self.path / MANIFEST_NAME), "manifest")
        except StoreError:
            return {}

    # -- best-of-run files ----------------------------------------------------------
    def best_paths(self, run_key: str) -> dict[str, Path]:
        """The files of a run's best (``xml``, ``sexp``, ``recording``) under ``best/``."""
        best = self.path / "best"
        return {
            "xml": best / f"{run_key}.xml",
            "sexp": best / f"{run_key}.sexp",
            "recording": best / f"{run_key}.npz",
        }

    def write_best_files(
        self, run_key: str, texts: dict[str, str], recording: dict[str, np.ndarray] | None
    ) -> None:
        """The best-of-run genotype files (``{"xml": ..., "sexp": ...}``) and (unless
        None) its recorded trial, each written whole."""
        paths = self.best_paths(run_key)
        paths["xml"].parent.mkdir(exist_ok=True)
        for kind, text in texts.items():
            write_atomic(paths[kind], text)
        if recording is not None:
            arrays = recording
            write_with(paths["recording"], lambda fh: np.savez_compressed(fh, **arrays))  # type: ignore[arg-type]

    def load_recording(
        self, run_key: str, shape: tuple[int, int] | None = None, genotype_xml: str | None = None
    ) -> dict[str, np.ndarray] | None:
        """A best-of-run's recorded trial; None when it is missing, unreadable or not
        sound (the caller can simulate it again): every array, of the (steps + 1,
        segments) ``shape`` if given, finite, and of ``genotype_xml`` if given and the
        file says whose it is (a recording copied from another run would not be)."""
        path = self.best_paths(run_key)["recording"]
        if not path.is_file():
            return None
        try:
            raw = read_bytes(path, "recording")
            with np.load(io.BytesIO(raw)) as data:
                saved = {k: data[k] for k in data.files}
        except (SnakegpError, OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile):
            return None
        return saved if _sound_recording(saved, shape, genotype_xml) else None

    def relative(self, path: Path) -> str:
        """``path`` relative to the experiment directory, as the summary names files."""
        return str(path.relative_to(self.path))

    def write_summary(self, summary: dict[str, Any]) -> Path:
        """Write summary.json whole; its path."""
        path = self.path / SUMMARY_NAME
        write_atomic(path, dump_json(summary))
        return path


#: Config keys that say how to compute, not what: they may change on --resume.
EXECUTION_KEYS = ("workers", "batch_size", "parallel_runs")


def started_config(path: Path) -> str | None:
    """The config an experiment started with, as its store keeps it (None: no store, or
    a store of schema 1 that kept it in config.yaml only)."""
    try:
        with ExperimentDir.open(path) as exp:
            return exp.store.meta("config")
    except StoreError:
        return None


def genotype_digest(genotype_xml: str) -> str:
    """What a recording says of the genotype it records."""
    return hashlib.sha256(genotype_xml.encode("utf-8")).hexdigest()


def _sound_recording(
    saved: dict[str, np.ndarray], shape: tuple[int, int] | None, genotype_xml: str | None
) -> bool:
    try:
        trajectory, contacts = saved["trajectory"], saved["ground_contacts"]
        damaged = saved["damaged"]
    except KeyError:
        return False
    if trajectory.ndim != 3 or trajectory.shape[2] != 3 or trajectory.dtype.kind != "f":
        return False
    if (
        contacts.shape != trajectory.shape[:2]
        or damaged.ndim != 1
        or damaged.dtype.kind not in "iu"
    ):
        return False
    if shape is not None and trajectory.shape[:2] != shape:
        return False
    if not np.isfinite(trajectory).all():
        return False
    whose = saved.get("genotype_sha256")
    return whose is None or genotype_xml is None or str(whose) == genotype_digest(genotype_xml)


def config_from_text(config_yaml: str, directory: Path | None = None) -> ExperimentConfig:
    """An effective config as a store keeps it (read as load_experiment_config reads
    config.yaml; its grammar file relative to ``directory``, the experiment's)."""
    data = yaml.safe_load(config_yaml)
    data = dict(data) if isinstance(data, dict) else {}
    data.setdefault("config_version", UNVERSIONED_CONFIG)
    if directory is not None:
        data = resolve_paths(data, directory)
    return load_config(ExperimentConfig, None, data)


def config_difference(started: str, now_yaml: str) -> str | None:
    """The first config key (dotted) whose value differs between two effective configs,
    besides the execution keys; None if they describe the same experiment."""
    a, b = _plain(started), _plain(now_yaml)
    if a is None or b is None:
        return "a config that is not valid YAML"
    for key in EXECUTION_KEYS:
        a.pop(key, None)
        b.pop(key, None)
    return _first_difference(a, b, "")


def _plain(config_yaml: str) -> dict[str, Any] | None:
    """An effective config as plain data, every key it omits with the value of its
    ``config_version`` (none: written before versions, 1): a config written before a
    key existed means what it meant then, so adding a key stops no resume. The
    version itself is dropped once it has given its values: two configs that mean
    the same experiment are the same whatever their versions. None: not YAML."""
    try:
        data = yaml.safe_load(config_yaml) or {}
    except yaml.YAMLError:  # an edited config.yaml: it is no config of this experiment
        return None
    if not isinstance(data, dict):
        return {}
    data = {"config_version": UNVERSIONED_CONFIG, **data}
    try:
        plain = to_mapping(load_config(ExperimentConfig, None, data))
    except ConfigError:
        return data
    plain.pop("config_version", None)
    if plain.get("grammar_file"):  # which file, and what it says, the digest compares
        plain["grammar_file"] = GRAMMAR_NAME
    return plain


def _first_difference(a: Any, b: Any, prefix: str) -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b), key=str):
            found = _first_difference(a.get(key), b.get(key), f"{prefix}{key}.")
            if found is not None:
                return found
        return None
    return None if a == b else f"config key '{prefix.rstrip('.')}'"


def _read_text(path: Path, what: str = "text") -> str:
    kind = {"JSON": "json", "config": "config"}.get(what, "text")
    return read_text(path, what, StoreError, kind=kind)


def _maybe_text(path: Path) -> str | None:
    try:
        return read_text(path, "text")
    except SnakegpError:
        return None


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(_read_text(path, "JSON"))
    except json.JSONDecodeError as exc:
        raise StoreError(f"{path} is not valid JSON ({exc.msg})") from None
    if not isinstance(data, dict):
        raise StoreError(f"{path} does not hold a JSON object")
    return data


_SWAP = threading.RLock()

#: The temporary names snakegp gives beside a file or directory it writes whole:
#: ``.NAME.tmp`` (a file written aside), ``.NAME.new-PID``/``.NAME.old-PID`` (a
#: directory built aside, an old one moved aside), as store.files makes them.
_OWN_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.(?:tmp|(?:new|old)-\d+)$")


def own_name(name: str) -> bool:
    """Whether snakegp writes an entry of this name in an experiment directory: one of
    :data:`OWN_NAMES`, or the temporary name of one (what a killed or failed write
    leaves, e.g. ``.export.new-PID``)."""
    if name in OWN_NAMES:
        return True
    match = _OWN_TEMPORARY.match(name)
    return bool(match and match.group("name") in OWN_NAMES)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def write_operator_copies(path: Path, operators: dict[str, dict[str, Any]] | None) -> None:
    """DIR/operators/MODULE.py: a copy of each named operator's module (the store keeps
    its file, digest and text; the copy is for reading)."""
    texts = {
        record["name"].partition(":")[0]: record["text"]
        for record in (operators or {}).values()
        if isinstance(record.get("text"), str)
    }
    if not texts:
        return
    folder = path / OPERATORS_DIR
    try:
        folder.mkdir(exist_ok=True)
    except OSError as exc:
        raise OutputError.of(exc, folder) from None
    for module, text in texts.items():
        write_atomic(folder / f"{module}.py", text)


def operator_difference(stored: str | None, given: dict[str, dict[str, Any]]) -> str | None:
    """What differs between the operators an experiment recorded (its store's JSON) and
    those a resume would run (None: the same code; an experiment made before operators
    were recorded has nothing to compare)."""
    if stored is None:
        return None
    try:
        started = json.loads(stored)
    except ValueError:
        return "its store's record of the operators it started with is unreadable"
    for key in sorted(set(started) | set(given)):
        before, now_ = started.get(key), given.get(key)
        if before is None or now_ is None:
            return f"{key} is not the operator the experiment started with"
        if before.get("sha256") != now_.get("sha256"):
            return (
                f"{key} ({now_.get('name')}): {now_.get('file')} (sha256 "
                f"{str(now_.get('sha256'))[:12]}) is not the code the experiment started "
                f"with (sha256 {str(before.get('sha256'))[:12]}, a copy in "
                f"{OPERATORS_DIR}/)"
            )
    return None


class DirectoryLock:
    """An exclusive lock on an experiment directory for the life of this process.

    A lock taken with ``lend=True`` may be taken again by the same process:
    ``snakegp reproduce`` holds its stage directories for the whole pipeline and
    lends them to its stages (a second ``flock`` on another descriptor of the same
    file would refuse its own process)."""

    #: (device, inode) of each lock file this process holds -> [descriptor, holders,
    #: lent]
    _held: dict[tuple[int, int], list[int]] = {}

    def __init__(self, path: Path, key: tuple[int, int]) -> None:
        self.path = path
        self._key: tuple[int, int] | None = key

    @classmethod
    def take(cls, directory: Path, lend: bool = False) -> DirectoryLock:
        """Lock ``directory`` for this process (an exclusive flock on its lock file, which
        holds our pid for messages), or raise StoreError if another process has it.
        With ``lend``, later takes in this process share the lock instead of failing."""
        path = directory / LOCK_NAME
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise StoreError(f"cannot lock {directory}: {exc.strerror}") from None
        info = os.fstat(fd)
        key = (info.st_dev, info.st_ino)
        if key in cls._held and cls._held[key][2]:
            os.close(fd)
            cls._held[key][1] += 1
            return cls(path, key)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
            os.close(fd)
            raise StoreError(f"{directory} is in use by snakegp (pid {holder})") from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError:  # a full disk: the pid is for messages only, the flock is held
            pass
        cls._held[key] = [fd, 1, lend]
        return cls(path, key)

    def release(self) -> None:
        """Give the lock up (once: a second release does nothing); the last holder in this
        process closes the lock file, which ends the flock."""
        key, self._key = self._key, None
        held = self._held.get(key) if key is not None else None
        if held is None:
            return
        held[1] -= 1
        if held[1] == 0:
            os.close(held[0])
            del self._held[key]  # type: ignore[arg-type]

    def __del__(self) -> None:
        self.release()

    @classmethod
    def _forget_in_child(cls) -> None:
        # A forked worker inherits the lock's descriptor, and an flock lives until
        # every descriptor of it is closed: a worker outliving a killed driver would
        # keep the experiment locked. Closing (never LOCK_UN, which would unlock the
        # parent too) leaves the parent the only holder.
        for fd, _holders, _lent in cls._held.values():
            try:
                os.close(fd)
            except OSError:
                pass
        cls._held.clear()


os.register_at_fork(after_in_child=DirectoryLock._forget_in_child)
