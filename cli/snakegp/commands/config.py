"""`snakegp config`: the resolved config, printed as YAML."""

from __future__ import annotations

import click

from snakegp.options import SET_OPTION, note_old_config_keys


@click.command()
@click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False),
    metavar="YAML",
    help="An experiment config (or an experiment's config.yaml); default: the built-in defaults.",
)
@SET_OPTION
def config(config_path: str | None, sets: tuple[str, ...]) -> None:
    """Print the resolved config as YAML (every key, defaults filled in) and exit.

    Nothing runs and nothing is written; the config is checked as evolve checks it
    (operators by their form only). docs/config.md describes every key."""
    from snakebot.config import dump_yaml
    from snakebot.experiments.configs import resolve_config

    click.echo(dump_yaml(resolve_config(config_path, None, False, {}, sets)), nl=False)
    note_old_config_keys(config_path, sets)
