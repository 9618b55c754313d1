"""Helpers of the CLI tests of every folder: a command as a user meets it, its one-line
error, and the bytes of a directory (to show that a refused command changed nothing)."""

from __future__ import annotations

import uuid
from pathlib import Path

from click.testing import CliRunner
from snakegp.main import main

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "experiments" / "smoke.yaml"


def run(*args: object):
    """The command as a user meets it; exceptions are results, not test errors."""
    return CliRunner().invoke(main, [str(a) for a in args])


def one_line_error(result, *fragments: str) -> str:
    """Exit code 2, one line on stderr starting with Error:, holding every fragment."""
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("Error: "), lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def tree_snapshot(directory: Path) -> dict[str, bytes]:
    """Every file of a directory (but the lock file) and its bytes."""
    return {
        str(p.relative_to(directory)): p.read_bytes()
        for p in sorted(directory.rglob("*"))
        if p.is_file() and p.name != ".snakegp.lock"
    }


def fresh_module(tmp_path: Path, monkeypatch, prefix: str, source: str) -> str:
    """The name of a new module holding ``source``, importable for this test only (a
    researcher's own code, under a name no other test has imported)."""
    name = f"{prefix}_{uuid.uuid4().hex[:8]}"
    folder = tmp_path / f"{prefix}-modules"
    folder.mkdir()
    (folder / f"{name}.py").write_text(source)
    monkeypatch.syspath_prepend(str(folder))
    return name
