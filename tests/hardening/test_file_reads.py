"""Every file snakegp reads goes through one reader: a regular file of bounded size.

Devices, FIFOs and symlinks to them are one-line errors; a FIFO must not block (each
such case runs in a process of its own with a timeout)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from hardening_helpers import SMOKE, one_line_error, run

#: Long enough for a loaded machine, far below "forever".
TIMEOUT = 120


def snakegp(*args: object, timeout: float = TIMEOUT) -> subprocess.CompletedProcess[str]:
    """A real snakegp process: a blocked read would hang it, and the timeout says so."""
    return subprocess.run(
        [sys.executable, "-m", "snakegp.main", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )


def one_line(done: subprocess.CompletedProcess[str], *fragments: str) -> str:
    assert done.returncode == 2, (done.returncode, done.stderr[-2000:])
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), done.stderr[-2000:]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe"
    os.mkfifo(path)
    return path


def test_show_grammar_of_dev_zero_is_refused_not_read():
    one_line_error(run("show-grammar", "/dev/zero"), "/dev/zero", "a device")


@pytest.mark.parametrize("suffix", [".sexp", ".xml", ""])
def test_a_program_that_is_dev_zero_or_a_link_to_it_is_refused(tmp_path, suffix):
    one_line_error(run("simulate", "--program", "/dev/zero"), "a device")
    link = tmp_path / f"x{suffix}"
    link.symlink_to("/dev/zero")
    one_line_error(run("simulate", "--program", link), str(link), "a device")
    out = tmp_path / "a.gif"
    one_line_error(run("replay", "--program", link, "--out", out), "a device")
    one_line_error(run("analyze", "--program", link, "--out", tmp_path / "g.json"), "a device")
    assert not out.exists()


@pytest.mark.parametrize(
    "args",
    [
        ("show-grammar", "{fifo}"),
        ("simulate", "--serpenoid", "0,0,0,0,0", "--config", "{fifo}"),
        ("evolve", "--config", "{fifo}", "--out", "{out}"),
        ("evolve", "--config", str(SMOKE), "--bnf", "{fifo}", "--out", "{out}"),
        ("simulate", "--program", "{fifo}"),
        ("show-grammar", "{grammar}", "--compare", "{fifo}"),
    ],
    ids=["show-grammar", "simulate-config", "evolve-config", "evolve-bnf", "program", "compare"],
)
def test_a_fifo_given_as_a_file_does_not_block(tmp_path, fifo, healthy_master, args):
    out = tmp_path / "out"
    grammar = healthy_master / "grammar.json"
    words = [a.format(fifo=fifo, out=out, grammar=grammar) for a in args]
    one_line(snakegp(*words), str(fifo), "FIFO")
    assert not out.exists()


def test_a_fifo_as_learn_grammar_out_does_not_block(tmp_path, fifo, healthy):
    # --out FILE is checked for being a learned grammar before it is replaced: that read
    # must not wait on a FIFO either
    target = tmp_path / "g.json"
    os.mkfifo(target)
    done = snakegp("learn-grammar", "--from", healthy, "--out", target, "-q")
    one_line(done, str(target))


def test_a_config_that_is_a_link_to_a_device_is_refused(tmp_path):
    link = tmp_path / "c.yaml"
    link.symlink_to("/dev/urandom")
    one_line_error(run("evolve", "--config", link, "--out", tmp_path / "o"), "a device")
    assert not (tmp_path / "o").exists()


def test_a_config_that_never_ends_is_refused(tmp_path):
    # /dev/zero is a path like any other: reading it whole would never end
    one_line_error(run("evolve", "--config", "/dev/zero", "--out", tmp_path / "e"), "is a device")
    assert not (tmp_path / "e").exists()


def test_a_genotype_file_larger_than_the_limit_is_refused_before_it_is_read(tmp_path):
    from snakebot.reading import LIMITS

    big = tmp_path / "big.sexp"
    with big.open("wb") as fh:
        fh.truncate(LIMITS["genotype"] + 1)  # sparse: no disk used
    one_line_error(run("simulate", "--program", big), "larger than")


def test_a_learned_grammar_that_is_a_directory_or_missing(tmp_path):
    one_line_error(run("show-grammar", tmp_path), "is a directory")
    one_line_error(run("show-grammar", tmp_path / "none.json"), "no such learned grammar")
