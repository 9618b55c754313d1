"""Which config a command runs with: a config file or an experiment directory's own,
with the options' overrides and ``--set`` on top; an adaptation's inherited from its
healthy experiment. The command line parses the options and calls these."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from snakebot.config import (
    ExperimentConfig,
    load_config,
    load_config_file,
    load_experiment_config,
    merge,
    to_mapping,
    with_settings,
    with_version_defaults,
)
from snakebot.errors import ConfigError, StoreError
from snakebot.store.database import DB_NAME
from snakebot.store.directory import (
    config_difference,
    config_from_text,
    experiment_config_yaml,
    started_config,
)
from snakebot.store.files import recover_siblings


def resolve_config(
    config_path: str | Path | None,
    out: Path | None,
    resume: bool,
    extra: dict[str, Any],
    sets: Sequence[str] = (),
) -> ExperimentConfig:
    """The config: from --config, or on --resume from the experiment directory itself,
    with the options' overrides ``extra`` and the ``--set`` items ``sets``.

    An experiment directory's own config.yaml (given to --config, or found on
    --resume) is read as what it meant when it was written."""
    extra = with_settings(extra, sets)
    if resume and config_path is None and out is not None:
        recover_siblings(out)  # a --force killed between its renames put the old one aside
        if not (out / "config.yaml").is_file() and (started := started_config(out)):
            base = to_mapping(config_from_text(started, out))
            return load_config(ExperimentConfig, None, merge(base, extra))
        if (out / "config.yaml").is_file():
            config_path = out / "config.yaml"
            check_kept_config(out, config_path)
    if config_path is not None and is_experiment_config(Path(config_path)):
        base = to_mapping(load_experiment_config(config_path))
        return load_config(ExperimentConfig, None, merge(base, extra))
    return load_config(ExperimentConfig, config_path, extra)


def check_kept_config(out: Path, path: Path) -> None:
    """Refuse to resume from a DIR/config.yaml that is no longer the config the store
    started with (edited, emptied), naming the file: no --config was given to blame."""
    started = started_config(out)
    if started is None:
        return
    difference = config_difference(started, experiment_config_yaml(load_experiment_config(path)))
    if difference is not None:
        raise StoreError(
            f"{path} is not the config the experiment started with ({difference} differs): "
            "restore it, or remove it to resume with the config its store keeps"
        )


def inherited_config(
    healthy: Path,
    config_path: str | Path | None,
    out: Path | None,
    resume: bool,
    extra: dict[str, Any],
    sets: Sequence[str] = (),
) -> tuple[ExperimentConfig, str | None]:
    """An adaptation's config: the ``--from`` experiment's own config.yaml, with the keys
    --config gives, then the options and --set on top (on --resume: the adaptation's
    own, as :func:`resolve_config`); and the line that says where it came from."""
    if resume:
        return resolve_config(config_path, out, resume, extra, sets), None
    source = healthy / "config.yaml"
    if not healthy.is_dir():
        raise StoreError(f"{healthy}: no such healthy experiment directory")
    if not is_experiment_config(source):
        raise StoreError(f"{healthy} holds no healthy experiment (no config.yaml, {DB_NAME})")
    data = to_mapping(load_experiment_config(source))
    note = f"settings from {source} (the --from experiment)"
    if config_path is not None:
        path = Path(config_path)
        if is_experiment_config(path):
            given = to_mapping(load_experiment_config(path))
        else:
            raw = load_config_file(path)
            version = raw.get("config_version", data["config_version"])
            if version != data["config_version"]:
                # An old version would bring its physics along, which the healthy
                # experiment's then differs from: name the key the user gave.
                raise ConfigError(
                    f"{config_path} gives config_version {version!r}, but {healthy} is an "
                    f"experiment of version {data['config_version']}: leave config_version "
                    "out (an adaptation inherits its healthy experiment's)"
                )
            given = with_version_defaults(raw)
        data = merge(data, given)
        keys = ", ".join(k for k in given if k != "config_version") or "nothing"
        note += f"; {config_path} sets {keys}"
    extra = with_settings(extra, sets)
    if sets:
        note += f"; --set {', '.join(s.partition('=')[0].strip() for s in sets)}"
    return load_config(ExperimentConfig, None, merge(data, extra)), note


def is_experiment_config(path: Path) -> bool:
    """Whether ``path`` is the config.yaml of an experiment directory."""
    return path.name == "config.yaml" and (path.parent / DB_NAME).is_file()
