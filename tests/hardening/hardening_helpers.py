"""Helpers of the hardening tests (a module of its own: `conftest` names are not unique);
the CLI helpers are shared by every folder of tests (tests/cli_helpers.py)."""

from __future__ import annotations

from cli_helpers import REPO, SMOKE, one_line_error, run, tree_snapshot

__all__ = ["REPO", "SMOKE", "one_line_error", "run", "tree_snapshot"]


def succeeded(result):
    """``result`` of a command that must succeed (its output in the failure message)."""
    assert result.exit_code == 0, (result.output, result.exception)
    return result


def adapt_smoke(healthy, out, *extra):
    """``snakegp adapt`` of the smoke config from ``healthy`` into ``out``, one worker."""
    return run(
        "adapt",
        "--from",
        healthy,
        "--config",
        SMOKE,
        "--out",
        out,
        "--workers",
        "1",
        "--quiet",
        *extra,
    )
