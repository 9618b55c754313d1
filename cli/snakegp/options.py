"""What the commands share: option groups, option parsers, output checks, executors.

Every parser turns bad input into a one-line :class:`~snakebot.errors.SnakegpError`
(exit code 2, no traceback) naming the option.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

from snakebot.config import ExperimentConfig, PhysicsConfig
from snakebot.errors import ConfigError, DamageError

if TYPE_CHECKING:  # imported where used: `snakegp CMD --help` must start fast
    from snakebot.evolution.loop import OnGeneration
    from snakebot.execution import Executor
    from snakebot.gp import Genotype
    from snakebot.store.interruption import Interruption

F = TypeVar("F", bound=Callable[..., Any])


# -- parsers ----------------------------------------------------------------------------


def parse_int(text: str, option: str, low: int, high: int) -> int:
    """An integer option in [low, high], or a one-line ConfigError."""
    try:
        value = int(text)
    except ValueError:
        shown = repr(text) if len(text) <= 30 else f"{text[:20]!r}... ({len(text)} characters)"
        raise ConfigError(f"{option} must be an integer in {low}..{high}, got {shown}") from None
    if not low <= value <= high:
        raise ConfigError(f"{option} must be an integer in {low}..{high}, got {value}")
    return value


def parse_float(text: str, option: str, high: float = math.inf) -> float:
    """A finite number in [0, high], or a one-line ConfigError."""
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{option} must be a number >= 0, got {text!r}") from None
    if not (math.isfinite(value) and 0 <= value <= high):
        bound = f" and <= {high:g}" if math.isfinite(high) else ""
        raise ConfigError(f"{option} must be a finite number >= 0{bound}, got {text}")
    return value


def parse_int_list(
    text: str | None, what: str, distinct: bool = False, once: str = "each segment is damaged once"
) -> tuple[int, ...]:
    """'3,7,11' -> (3, 7, 11); a clear DamageError for anything else (with ``distinct``,
    also for a repeated number, saying why with ``once``)."""
    if text is None:
        return ()
    if text.strip() == "":  # an empty list must not mean "no damage" (or the default)
        raise DamageError(f"{what} is empty: give e.g. 3,7,11, or leave {what} out")
    out = []
    for part in text.split(","):
        part = part.strip()
        try:
            out.append(int(part))
        except ValueError:
            raise DamageError(
                f"{what}: '{part}' is not an integer (expected e.g. 3,7,11)"
            ) from None
    if distinct and len(set(out)) != len(out):
        twice = next(v for v in out if out.count(v) > 1)
        raise DamageError(f"{what}: {twice} appears twice ({once})")
    return tuple(out)


def parse_segments(
    text: str | None, physics: PhysicsConfig, option: str = "--segments"
) -> tuple[int, ...]:
    """Segment indices given to ``option`` ('3,7'): distinct integers, each a segment with
    a joint, sorted; a one-line DamageError naming the option otherwise. The one check
    of indices a user gives on the command line (the core guards its own input)."""
    from snakebot.physics import check_damaged

    return check_damaged(parse_int_list(text, option, distinct=True), physics, option)


def parse_arms(text: str | None) -> list[str] | None:
    """``--arms G,G*,G*+``: the adaptation arms (adaptation.arms), each known and
    named once (None: not given)."""
    from snakebot.config import ARMS

    if text is None:
        return None
    names = [part.strip() for part in text.split(",")]
    known = ", ".join(ARMS)
    for name in names:
        if name not in ARMS:
            shown = repr(name) if name else "an empty name"
            raise ConfigError(f"--arms: {shown} is not an arm (choose from {known})")
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise ConfigError(f"--arms names {twice} twice")
    return names


def parse_floats(text: str, count: int, what: str) -> tuple[float, ...]:
    """``count`` comma-separated finite numbers."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != count:
        raise ConfigError(f"{what}: expected {count} comma-separated numbers, got {len(parts)}")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ConfigError(f"{what}: '{text}' has a value that is not a number") from None
    for part, value in zip(parts, values, strict=True):
        if not math.isfinite(value) or abs(value) > 1e6:
            raise ConfigError(f"{what}: {part} is not a finite number of at most 1e6 in size")
    return values


# -- output files -----------------------------------------------------------------------


def check_output(path: Path, force: bool, ours: Callable[[Path], bool], what: str) -> None:
    """Refuse to overwrite an existing file that does not look like this command's own
    output (``ours(path)``), unless ``force``: a mistyped --out must not replace an
    experiment's manifest or summary."""
    if force or not path.exists():
        return
    if path.is_dir():
        raise ConfigError(f"{path} is a directory, not {what}")
    if not ours(path):
        raise ConfigError(
            f"{path} exists and is not {what}: choose another --out, or give --force to replace it"
        )


def json_with(path: Path, key: str, value: object = None) -> bool:
    """Whether ``path`` is a JSON object with ``key`` (equal to ``value`` if given)."""
    import json

    from snakebot.errors import SnakegpError
    from snakebot.reading import read_text

    try:
        data = json.loads(read_text(path, "JSON", kind="json"))
    except (SnakegpError, ValueError, RecursionError):
        return False
    return isinstance(data, dict) and key in data and (value is None or data[key] == value)


def first_line_is(path: Path, line: str) -> bool:
    from snakebot.errors import SnakegpError
    from snakebot.reading import read_text

    try:  # the reader: a FIFO or a device given as --out must not block nor fill memory
        return read_text(path, "text").partition("\n")[0] == line
    except SnakegpError:
        return False


# -- a gait to run: a genotype file or two expressions, a damage, a config ---------------

_GENOTYPE_OPTIONS = [
    click.option(
        "--program",
        type=click.Path(dir_okay=False),
        metavar="FILE",
        help="A genotype file (.xml or .sexp).",
    ),
    click.option("--horizontal", metavar="SEXPR", help="Horizontal actuator (pitch) expression."),
    click.option("--vertical", metavar="SEXPR", help="Vertical actuator (yaw) expression."),
]

#: ``--set SECTION.KEY=VALUE`` on every command that takes a config
#: (:func:`snakebot.config.with_settings`).
SET_OPTION = click.option(
    "--set",
    "sets",
    multiple=True,
    metavar="SECTION.KEY=VALUE",
    help="Override one config key, checked as in the YAML file (repeatable): "
    "--set physics.friction_mu=2 --set fidelity.trials=1.",
)


def _refuse_damaged(ctx: click.Context, _param: click.Parameter, value: str | None) -> None:
    """``--damaged`` on a command that takes segment indices: in ``adapt`` it is a count
    of damaged segments per damage level, so here it would mean something else."""
    if value is not None:
        example = value.strip() or "3,7"
        raise click.UsageError(
            f"{ctx.info_name}: --damaged is a count of segments in `adapt`; name segment "
            f"indices with --segments {example}"
        )


_TRIAL_OPTIONS = [
    # segment indices, as `adapt --segments` takes them (`adapt --damaged` is a count)
    click.option(
        "--segments",
        metavar="S,S,...",
        help="Damaged segments by index (their joints do what physics.damage_mode says).",
    ),
    click.option(
        "--damaged",
        hidden=True,
        expose_value=False,
        callback=_refuse_damaged,
        help="Refused: a count in `adapt`; segment indices are --segments.",
    ),
    click.option(
        "--config",
        "config_path",
        type=click.Path(dir_okay=False),
        metavar="YAML",
        help="Take the physics settings from this experiment config.",
    ),
    SET_OPTION,
]


def _apply(options: Sequence[Callable[[Any], Any]], command: F) -> F:
    for option in reversed(options):  # the first listed comes first in --help
        command = option(command)
    return command


def genotype_options(command: F) -> F:
    """--program FILE, --horizontal SEXPR, --vertical SEXPR (see :func:`genotype_from`)."""
    return _apply(_GENOTYPE_OPTIONS, command)


def trial_options(command: F) -> F:
    """--segments S,S,..., --config YAML and --set (``--damaged`` is refused: see
    :func:`_refuse_damaged`)."""
    return _apply(_TRIAL_OPTIONS, command)


def genotype_given(program: str | None, horizontal: str | None, vertical: str | None) -> bool:
    return program is not None or horizontal is not None or vertical is not None


def genotype_from(
    program: str | None,
    horizontal: str | None,
    vertical: str | None,
    config: ExperimentConfig | None = None,
) -> Genotype:
    """The genotype of --program, or of --horizontal and --vertical (both needed), read
    with the grammar of ``config`` (its grammar_file; default: Fig. 4)."""
    from snakebot.experiments.grammars import configured_rules
    from snakebot.gp import genotype_from_sexprs, load_genotype

    rules = configured_rules(config) if config is not None else None
    if program is not None:
        if horizontal is not None or vertical is not None:
            raise click.UsageError("give --program or --horizontal/--vertical, not both")
        return load_genotype(program, rules)
    if horizontal is None or vertical is None:
        raise click.UsageError("--horizontal and --vertical go together")
    return genotype_from_sexprs(horizontal, vertical, rules)


# -- experiments: evolve and adapt ------------------------------------------------------


def _note_old_spelling(old: str, new: str) -> None:
    """Say, after a command that succeeded, that it was given an old spelling (an error
    stays one line: the note is not printed then)."""
    click.echo(f"note: {old} is spelt {new} now; the old spelling still works", err=True)


def note_old_config_keys(config_path: str | Path | None, sets: Sequence[str]) -> None:
    """Say, after a command that succeeded, that its ``--config`` file or a ``--set``
    gave a config key in an old spelling (which loads as the new one). An experiment's
    own config.yaml is left alone: it keeps the spelling it was written with."""
    from snakebot.config import current_spelling, load_yaml, old_spellings
    from snakebot.errors import SnakegpError
    from snakebot.experiments.configs import is_experiment_config

    keys = (item.partition("=")[0].strip() for item in sets)
    found = [(key, new) for key in keys if (new := current_spelling(key)) is not None]
    if config_path is not None and not is_experiment_config(Path(config_path)):
        try:
            found += old_spellings(load_yaml(config_path))
        except SnakegpError:  # read once already: the command would have said
            pass
    for old, new in dict(found).items():
        _note_old_spelling(f"config key {old}", new)


def old_spelling(old: str, new: str, parameter: str, **option: Any) -> Callable[[F], F]:
    """Keep ``old``, the former spelling of the option ``new`` (whose parameter is
    ``parameter``), working: hidden from --help, it gives the command the same value,
    and the command then notes the new spelling (docs/glossary.md says why the names
    changed). Both at once is a usage error."""
    hidden = f"old_{parameter}"

    def decorate(command: F) -> F:
        @functools.wraps(command)
        def with_old(**kwargs: Any) -> Any:
            given = kwargs.pop(hidden)
            if given is not None:
                if kwargs.get(parameter) is not None:
                    raise click.UsageError(f"give {new} once (not also {old})")
                kwargs[parameter] = given
            done = command(**kwargs)
            if given is not None:
                _note_old_spelling(old, new)
            return done

        return click.option(old, hidden, hidden=True, **option)(with_old)  # type: ignore[return-value]

    return decorate


def grammar_file_option(command: F) -> F:
    """``--grammar-file FILE.bnf`` on evolve and adapt: the grammar file of the programs
    (config key grammar_file); ``--bnf`` is its old spelling."""
    command = old_spelling("--bnf", "--grammar-file", "bnf", type=click.Path(dir_okay=False))(
        command
    )
    return click.option(  # type: ignore[no-any-return]
        "--grammar-file",
        "bnf",
        type=click.Path(dir_okay=False),
        metavar="FILE.bnf",
        help="The grammar file of the programs (grammar_file; default: the paper's Fig. 4, "
        "snakebot.bnf; docs/gp.md).",
    )(command)


#: The decorator evolve and adapt take the grammar file with (the name it had).
BNF_OPTION = grammar_file_option


def experiment_from(command: F) -> F:
    """The experiment a read-only command reads, named as every command names the
    experiment it reads: ``--from DIR``. The old spelling, a positional DIR, still
    works and says once, after the command, that it is the old one. The command
    receives ``directory``."""
    name = command.__name__.replace("_", "-")

    @functools.wraps(command)
    def with_directory(old_dir: Path | None, from_dir: Path | None, **kwargs: Any) -> Any:
        if old_dir is not None and from_dir is not None:
            raise click.UsageError(f"give the experiment once: --from {from_dir} (not {old_dir})")
        if old_dir is None and from_dir is None:
            raise click.UsageError("give the experiment directory: --from DIR")
        done = command(directory=from_dir or old_dir, **kwargs)
        if old_dir is not None:
            _note_old_spelling(f"'snakegp {name} DIR'", f"'snakegp {name} --from DIR'")
        return done

    decorated = click.argument(
        "old_dir", required=False, metavar="[DIR]", type=click.Path(path_type=Path)
    )(with_directory)
    return click.option(  # type: ignore[return-value]
        "--from",
        "from_dir",
        type=click.Path(path_type=Path),
        metavar="DIR",
        help="The experiment directory (a positional DIR is the old spelling).",
    )(decorated)


def experiment_options(command: F) -> F:
    """The options every experiment command takes (its config, directory, resume/force,
    seed, workers, progress and execution). ``--resume DIR`` is ``--out DIR --resume``:
    the command receives ``resume`` as a flag and ``out`` as the directory."""

    @functools.wraps(command)
    def resume_in(**kwargs: Any) -> Any:
        given = kwargs.get("resume")
        if given:  # --resume DIR
            if kwargs.get("out") is not None and Path(kwargs["out"]) != Path(given):
                raise click.UsageError(
                    f"--resume {given} and --out {kwargs['out']} name two directories"
                )
            kwargs["out"] = Path(given)
        kwargs["resume"] = given is not None
        done = command(**kwargs)
        note_old_config_keys(kwargs.get("config_path"), kwargs.get("sets") or ())
        return done

    return _apply(
        [
            click.option(
                "--config",
                "config_path",
                type=click.Path(dir_okay=False),
                metavar="YAML",
                help="Experiment config (evolve: required unless --resume; adapt: default "
                "the --from experiment's own).",
            ),
            click.option(
                "--out",
                type=click.Path(file_okay=False, path_type=Path),
                help="Experiment directory (default: runs/<command>-<timestamp>).",
            ),
            click.option("--seed", type=int, help="Experiment seed (seed)."),
            click.option(
                "--workers", type=int, help="Worker processes, 0 = one per core (workers)."
            ),
            click.option(
                "--resume",
                is_flag=False,
                flag_value="",
                default=None,
                metavar="[DIR]",
                help="Continue the experiment in DIR (--resume DIR), or in --out.",
            ),
            click.option("--force", is_flag=True, help="Replace the experiment in --out."),
            click.option("--quiet", is_flag=True, help="No progress display."),
            SET_OPTION,
            *_EXECUTION_OPTIONS,
        ],
        resume_in,  # type: ignore[arg-type]
    )  # type: ignore[return-value]


_EXECUTION_OPTIONS = [
    click.option(
        "--parallel-runs",
        type=int,
        help="Runs evolved side by side, 0 = one more than the workers (parallel_runs).",
    ),
    click.option(
        "--dask",
        metavar="ADDRESS|local",
        help="Evaluate on a Dask cluster: a scheduler address (tcp://HOST:8786), or 'local' "
        "for a LocalCluster with one single-threaded worker per core (or --workers).",
    ),
]


def overrides(**options: Any) -> dict[str, Any]:
    """Config overrides from options (None: not given). Keys are config keys; a dotted
    key (``evolution.population``) goes into its section."""
    out: dict[str, Any] = {}
    for key, value in options.items():
        if value is None:
            continue
        section, _, name = key.rpartition(".")
        (out.setdefault(section, {}) if section else out)[name] = value
    return out


def check_resume_flags(resume: bool, force: bool, out: object) -> None:
    """The usage rules that --resume and --force share in every experiment command."""
    if resume and force:
        raise click.UsageError("--resume and --force exclude each other")
    if resume and out is None:
        raise click.UsageError("--resume needs --out DIR")


def set_resume_hint(
    command: str, out: Path | None = None, replacing: bool = False
) -> Interruption | None:
    """The command that continues what is running, for the message Ctrl-C prints; with
    ``out``, the experiment directory it writes (called before anything is written),
    and whether it replaces the one there (``--force``). Kept by the running command's
    :class:`~snakebot.store.interruption.Interruption` (the entry point's, snakegp.main).

    :return: that interruption, for the experiment that replaces the one in ``out`` to
        tell it when it did (None: the command was invoked without snakegp.main)."""
    from snakebot.store.interruption import Interruption

    interruption = click.get_current_context().find_object(Interruption)
    if interruption is not None:
        interruption.expect(command, out, replacing)
    return interruption


def resume_command(command: str, out: Path, *extra: str) -> str:
    """``snakegp COMMAND ... --out DIR --resume``, quoted for a shell."""
    import shlex

    words = ["snakegp", command, *extra, "--out", str(out), "--resume"]
    return " ".join(shlex.quote(w) for w in words)


def run_with_progress(
    workers: int,
    dask: str | None,
    total_runs: int,
    generations_per_run: int,
    quiet: bool,
    job: Callable[[Executor, OnGeneration], Any],
    total_generations: int | None = None,
) -> Any:
    """Run ``job(executor, on_generation)`` on the executor of --workers/--dask, with a
    live progress display; the executor is closed however the job ends."""
    from snakebot.execution import make_executor
    from snakegp.render import Progress

    total = total_generations or total_runs * (generations_per_run + 1)
    progress = Progress(total_runs, total, quiet)
    try:
        with make_executor(workers, dask) as executor:
            return job(executor, progress.on_generation)
    finally:
        progress.close()
