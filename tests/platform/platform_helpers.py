"""Helpers of the platform tests (a module of its own: `conftest` names are not unique);
the CLI helpers are shared by every folder of tests (tests/cli_helpers.py)."""

from __future__ import annotations

from cli_helpers import REPO, SMOKE, one_line_error, run, tree_snapshot

__all__ = ["REPO", "SMOKE", "one_line_error", "run", "tree_snapshot"]
