"""Helpers of the report tests: the CLI in-process, and a page rendered by headless Chromium."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner
from snakegp.main import main

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "experiments" / "smoke.yaml"
CHROMIUM_CANDIDATES = ("chromium", "/usr/bin/chromium")


def invoke(*args: object):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def chromium() -> str:
    """The chromium executable; the test fails (not skips) without it."""
    for name in CHROMIUM_CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    pytest.fail(
        "headless Chromium is needed to check the HTML report: run `bash scripts/setup.sh "
        "--test` (it installs Debian's chromium package)"
    )


@dataclass(frozen=True)
class RenderedPage:
    dom: str  # the DOM after the load event
    console: list[str]  # console messages the page itself produced

    def body_attribute(self, name: str) -> str | None:
        body = re.search(r"<body\b[^>]*>", self.dom)
        assert body is not None, self.dom[:500]
        found = re.search(rf'\b{name}="([^"]*)"', body.group(0))
        return found.group(1) if found else None


def render(page: Path) -> RenderedPage:
    """Load ``page`` from disk in headless Chromium (no network) and dump its DOM."""
    url = page.resolve().as_uri()
    # Chromium puts a Unix socket in its temporary directory, and a socket path may not be
    # longer than 107 bytes: a short directory of its own, whatever TMPDIR is.
    short = "/tmp" if os.path.isdir("/tmp") else None
    with tempfile.TemporaryDirectory(prefix="snakegp-chromium-", dir=short) as profile:
        done = subprocess.run(
            [
                chromium(),
                "--headless",
                "--disable-gpu",
                "--no-sandbox",
                "--no-first-run",
                f"--user-data-dir={profile}",
                "--virtual-time-budget=5000",
                "--window-size=800,600",
                "--enable-logging=stderr",
                "--v=0",
                "--dump-dom",
                url,
            ],
            capture_output=True,
            text=True,
            timeout=120,
            env={**os.environ, "TMPDIR": profile},
        )
    assert done.returncode == 0, done.stderr[-2000:]
    console = [
        line for line in done.stderr.splitlines() if ":CONSOLE" in line or "Uncaught" in line
    ]
    return RenderedPage(done.stdout, console)
