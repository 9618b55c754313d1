"""The command group loads each command when it runs: `snakegp --help` imports neither
scipy nor matplotlib (what made it take seconds), and lists every command."""

from __future__ import annotations

import json
import subprocess
import sys

import click
from click.testing import CliRunner
from snakegp.main import COMMANDS, load_command, main

HEAVY = ("scipy", "matplotlib", "pandas", "sympy")


def _imported_after(code: str) -> list[str]:
    probe = f"import sys\n{code}\nimport json\nprint(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    modules = json.loads(done.stdout.strip().splitlines()[-1])
    return [m for m in HEAVY if m in modules]


def test_help_imports_no_heavy_module():
    code = (
        "from snakegp.main import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit as e:\n    assert e.code == 0, e.code"
    )
    assert _imported_after(code) == []


#: What a command imports only when it runs: the experiment directory, the grammar,
#: GP, evolution, experiments, reports and physics (a command's --help needs none). The
#: store package itself loads with the Ctrl-C handler every command installs
#: (snakebot.store.interruption), and with it the database module: its SQLite only.
LIBRARY = (
    "snakebot.report",
    "snakebot.pipeline",
    "snakebot.experiments",
    "snakebot.analysis",
    "snakebot.evolution",
    "snakebot.gp",
    "snakebot.results",
    "snakebot.fidelity",
    "snakebot.store.directory",
    "snakebot.grammar",
)


def test_every_commands_help_imports_no_heavy_module_and_no_layer_that_runs_anything():
    names = list(COMMANDS)
    code = (
        "from snakegp.main import main\n"
        f"for name in {names!r}:\n"
        "    try:\n        main([name, '--help'])\n"
        "    except SystemExit as e:\n        assert e.code == 0, (name, e.code)\n"
    )
    assert _imported_after(code) == []
    probe = f"import sys\n{code}\nimport json\nprint(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    modules = json.loads(done.stdout.strip().splitlines()[-1])
    assert [m for m in modules if m.startswith(LIBRARY)] == []


def test_every_command_loads_under_its_name_with_the_listed_help():
    for name, (_, line) in COMMANDS.items():
        command = load_command(name)
        assert isinstance(command, click.Command) and command.name == name
        first = " ".join((command.help or "").split())
        assert first.startswith(line.removesuffix("...")), (name, line, first)


def test_help_lists_every_command_and_unknown_ones_fail():
    with click.Context(main) as ctx:
        assert main.list_commands(ctx) == list(COMMANDS)
        assert main.get_command(ctx, "nosuch") is None
    assert CliRunner().invoke(main, ["--help"]).exit_code == 0
    assert CliRunner().invoke(main, ["nosuch"]).exit_code == 2


def test_every_commands_help_is_plain_text_with_examples_that_apply():
    for name in COMMANDS:
        result = CliRunner().invoke(main, [name, "--help"], terminal_width=200)
        assert result.exit_code == 0, name
        for markup in ("``", ":func:", ":class:", ":mod:", ":data:"):
            assert markup not in result.output, (name, markup)
        # the --set example names keys every command that takes a config uses
        assert "evolution.population=50" not in result.output, name
