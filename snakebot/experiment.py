"""An experiment directory: config, manifest, store, genotype files, summary, figures.

DIR/config.yaml        the effective config
DIR/manifest.json      versions, git commit, host, seeds, physics, times
DIR/store.sqlite       runs, generations, individuals (snakebot.store)
DIR/best/RUN.xml|.sexp best-of-run genotypes, RUN.npz their recorded trials
DIR/figures/           PNG and SVG
DIR/summary.json       for scripts
"""

from __future__ import annotations

import datetime as dt
import json
import platform
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import snakebot
from snakebot.config import ExperimentConfig, PhysicsConfig, from_mapping, load_yaml
from snakebot.errors import StoreError
from snakebot.gp import Genotype, angle_tables, save_genotype
from snakebot.physics import Recording, physics_settings, record
from snakebot.store import DB_NAME, SCHEMA_VERSION, Store, dump_json, write_atomic

CONFIG_NAME = "config.yaml"
MANIFEST_NAME = "manifest.json"
SUMMARY_NAME = "summary.json"


def default_out(command: str) -> Path:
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
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


@dataclass
class ExperimentDir:
    """Opens or creates an experiment directory, refusing to mix two experiments."""

    path: Path
    kind: str  # "evolve" | "adapt"
    store: Store

    @classmethod
    def create(
        cls,
        path: Path,
        kind: str,
        config_yaml: str,
        resume: bool,
        force: bool,
        extra_meta: dict[str, str] | None = None,
    ) -> tuple[ExperimentDir, bool]:
        """(directory, resumed). A new directory gets config and manifest first."""
        db = path / DB_NAME
        if db.exists():
            if force:
                shutil.rmtree(path)
            elif resume:
                stored_kind = Store.open(path).meta("kind")
                if stored_kind != kind:
                    raise StoreError(f"{path} holds a '{stored_kind}' experiment, not '{kind}'")
                stored = (path / CONFIG_NAME).read_text(encoding="utf-8")
                if _without_execution(stored) != _without_execution(config_yaml):
                    raise StoreError(
                        f"{path}: the config differs from the one the experiment started with; "
                        "resume without --config and overrides "
                        "(other than --workers, --parallel-runs, --dask)"
                    )
                store = Store.open(path)
                manifest = json.loads((path / MANIFEST_NAME).read_text(encoding="utf-8"))
                manifest.setdefault("resumed_at", []).append(now())
                write_atomic(path / MANIFEST_NAME, dump_json(manifest))
                return cls(path, kind, store), True
            else:
                raise StoreError(
                    f"{path} already holds an experiment: use --resume to continue it or "
                    "--force to replace it"
                )
        elif resume:
            raise StoreError(f"{path} holds no experiment to resume")
        if path.exists() and any(path.iterdir()):
            raise StoreError(f"{path} is not empty and is not an experiment directory")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create {path}: {exc.strerror}") from None
        write_atomic(path / CONFIG_NAME, config_yaml)
        store = Store(db)
        store.set_meta({"kind": kind, "schema_version": str(SCHEMA_VERSION), **(extra_meta or {})})
        return cls(path, kind, store), False

    @classmethod
    def open(cls, path: Path) -> ExperimentDir:
        if not path.is_dir():
            raise StoreError(f"{path}: no such experiment directory")
        store = Store.open(path)
        return cls(path, store.meta("kind") or "evolve", store)

    def config(self) -> ExperimentConfig:
        return from_mapping(ExperimentConfig, load_yaml(self.path / CONFIG_NAME))

    def write_manifest(
        self, config: ExperimentConfig, seeds: dict[str, Any], extra: dict[str, Any] | None = None
    ) -> None:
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
            "seeds": seeds,
            "physics": physics_settings(config.physics),
            "started_at": now(),
            **(extra or {}),
        }
        write_atomic(path, dump_json(manifest))

    def note_execution(self, execution: dict[str, Any]) -> None:
        """Append how this session computes (backend, workers) to the manifest."""
        path = self.path / MANIFEST_NAME
        manifest = json.loads(path.read_text(encoding="utf-8"))
        manifest.setdefault("execution", []).append({**execution, "at": now()})
        write_atomic(path, dump_json(manifest))

    def finish_manifest(self) -> None:
        path = self.path / MANIFEST_NAME
        manifest = json.loads(path.read_text(encoding="utf-8"))
        manifest["finished_at"] = now()
        write_atomic(path, dump_json(manifest))

    # -- best-of-run files ----------------------------------------------------------
    def best_paths(self, run_key: str) -> dict[str, Path]:
        best = self.path / "best"
        return {
            "xml": best / f"{run_key}.xml",
            "sexp": best / f"{run_key}.sexp",
            "recording": best / f"{run_key}.npz",
        }

    def write_best(
        self, run_key: str, genotype: Genotype, physics: PhysicsConfig, damaged: tuple[int, ...]
    ) -> Recording:
        """Write the best-of-run genotype files and its recorded trial."""
        paths = self.best_paths(run_key)
        paths["xml"].parent.mkdir(exist_ok=True)
        for kind in ("xml", "sexp"):
            tmp = paths[kind].with_name(f".tmp-{paths[kind].name}")
            save_genotype(genotype, tmp)
            tmp.replace(paths[kind])
        pitch, yaw = angle_tables(genotype, physics)
        rec = record(pitch, yaw, physics, damaged)
        tmp = paths["recording"].with_name(f".tmp-{run_key}.npz")
        with open(tmp, "wb") as fh:
            np.savez_compressed(
                fh,
                trajectory=rec.trajectory,
                ground_contacts=rec.ground_contacts,
                joint_angles=rec.joint_angles,
                damaged=np.array(damaged, int),
            )
        tmp.replace(paths["recording"])
        return rec

    def load_recording(self, run_key: str) -> dict[str, np.ndarray] | None:
        path = self.best_paths(run_key)["recording"]
        if not path.is_file():
            return None
        with np.load(path) as data:
            return {k: data[k] for k in data.files}

    def relative(self, path: Path) -> str:
        return str(path.relative_to(self.path))

    def write_summary(self, summary: dict[str, Any]) -> Path:
        path = self.path / SUMMARY_NAME
        write_atomic(path, dump_json(summary))
        return path


#: Config keys that say how to compute, not what: they may change on --resume.
EXECUTION_KEYS = ("workers", "batch_size", "parallel_runs")


def _without_execution(config_yaml: str) -> str:
    import yaml

    data = yaml.safe_load(config_yaml) or {}
    for key in EXECUTION_KEYS:
        data.pop(key, None)
    return json.dumps(data, sort_keys=True)
