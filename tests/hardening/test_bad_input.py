"""Bad input and faults that gave tracebacks: one line, exit code 2, nothing lost."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml
from hardening_helpers import SMOKE, adapt_smoke, one_line_error, run, tree_snapshot
from store_helpers import committed_generations

from snakebot.store import files as store_files


def config_file(path, text: str):
    path.write_text(text)
    return path


# -- damaged stores and disks ------------------------------------------------------------


def test_damaged_stores_are_one_line_errors(healthy):
    store = healthy / "store.sqlite"
    good = store.read_bytes()
    cases = {
        "cut in half": good[: len(good) // 2],
        "a text file": b"hello, this is not a database\n" * 200,
        "random bytes in a page": good[:8192] + os.urandom(4096) + good[12288:],
    }
    for what, data in cases.items():
        store.write_bytes(data)
        for wal in ("store.sqlite-wal", "store.sqlite-shm"):
            (healthy / wal).unlink(missing_ok=True)
        for command in (
            ["report", healthy],
            ["evolve", "--out", healthy, "--resume"],
            ["learn-grammar", "--from", healthy, "-q"],
        ):
            line = one_line_error(run(*command), str(store))
            assert "damaged" in line or "not a snakegp results store" in line, (what, line)
        assert store.read_bytes() == data  # reading it changed nothing
    store.write_bytes(b"")
    one_line_error(run("report", healthy), "not a snakegp results store")
    assert store.read_bytes() == b""  # no fresh schema written into it


def test_a_full_disk_is_one_line_and_leaves_no_partial_files(healthy, monkeypatch):
    before = (healthy / "summary.json").read_bytes()
    real_open = open

    def full_disk_open(path, mode="r", *args, **kwargs):
        handle = real_open(path, mode, *args, **kwargs)
        if "w" in mode:
            handle.write(b"partial")
            handle.close()
            raise OSError(errno.ENOSPC, "No space left on device")
        return handle

    monkeypatch.setattr(store_files, "open", full_disk_open, raising=False)
    line = one_line_error(run("report", healthy), "no space left on", "while writing")
    assert "summary.json" in line or "figures" in line or "best" in line
    assert (healthy / "summary.json").read_bytes() == before
    assert not list(healthy.rglob(".*.tmp"))


# -- values the core would reject --------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("physics:\n  control_dt: 11.0\n", "physics.control_dt"),
        (f"physics:\n  ode_seed: {2**64}\n", "physics.ode_seed"),
        ("first_run: 99999999999999999999\n", "first_run"),
        ("runs: 99999999999999999999999\n", "runs"),
        ("evolution:\n  population: 99999999999999999999\n", "evolution.population"),
        ("gp:\n  max_size: 1\n  init_min_depth: 2\n  init_max_depth: 2\n", "gp.max_size"),
    ],
)
def test_out_of_range_configs_write_nothing(tmp_path, text, key):
    bad = config_file(tmp_path / "bad.yaml", text)
    out = tmp_path / "never"
    one_line_error(run("evolve", "--config", bad, "--out", out, "--quiet"), f"'{key}'")
    assert not out.exists()


def test_huge_option_values_write_nothing(tmp_path):
    out = tmp_path / "never"
    for option in (["--runs", "99999999999999999999999"], ["--population", "10" * 10]):
        one_line_error(run("evolve", "--config", SMOKE, "--out", out, "--quiet", *option))
        assert not out.exists()


@pytest.mark.parametrize(
    "values",
    ["nan,0.25,0.3,0.7,1.5", "0.5,inf,0.3,0.7,1.5", "1e400,0,0,0,0", "0.5,0.25,1e308,0.7,1"],
)
def test_non_finite_serpenoids_are_refused(values):
    one_line_error(run("simulate", "--serpenoid", values), "--serpenoid")


def test_deeply_nested_xml_is_refused(tmp_path):
    level = '<STM rule="2.1"><STM1 rule="3"><OP1 rule="4.1">sin</OP1>'
    close = "</STM1></STM>"
    leaf = '<STM rule="2.3"><VAR rule="7.1">time</VAR></STM>'
    tree = f'<GP rule="1">{level * 900}{leaf}{close * 900}</GP>'
    other = f'<GP rule="1">{leaf}</GP>'
    xml = tmp_path / "deep.xml"
    xml.write_text(
        f'<genotype version="1"><horizontal>{tree}</horizontal>'
        f"<vertical>{other}</vertical></genotype>"
    )
    one_line_error(run("simulate", "--program", xml), "nested more than")


def test_unbounded_grammar_numbers_are_refused(healthy, tmp_path):
    one_line_error(
        run("learn-grammar", "--from", healthy, "--smoothing", "1e308", "-q"), "--smoothing"
    )
    grammar = json.loads((healthy / "grammar.json").read_text())
    grammar["entries"][0]["arv"] = 1e308
    bad = tmp_path / "bad-grammar.json"
    bad.write_text(json.dumps(grammar))
    out = tmp_path / "a"
    one_line_error(
        run(
            "adapt",
            "--damaged",
            "2",
            "--from",
            healthy,
            "--grammar",
            bad,
            "--config",
            SMOKE,
            "--out",
            out,
            "--quiet",
        ),
        "reward values",
    )
    assert not out.exists()


def test_duplicate_grammar_entries_and_empty_segment_lists_are_refused(healthy, tmp_path):
    data = json.loads((healthy / "grammar.json").read_text())
    data["entries"].append(dict(data["entries"][0], arv=123))
    bad = tmp_path / "dup.json"
    bad.write_text(json.dumps(data))
    one_line_error(run("show-grammar", bad), "appears twice")
    one_line_error(adapt_smoke(healthy, tmp_path / "a", "--grammar", bad), "appears twice")
    one_line_error(
        run("simulate", "--serpenoid", "0.5,0.25,0.3,0.7,1.5", "--segments", ""),
        "--segments is empty",
    )
    one_line_error(
        run(
            "adapt", "--from", healthy, "--config", SMOKE, "--out", tmp_path / "a", "--damaged", " "
        ),
        "--damaged is empty",
    )
    assert not (tmp_path / "a").exists()


def test_a_number_in_exponent_form_is_a_number(tmp_path):
    good = config_file(tmp_path / "c.yaml", "physics:\n  max_torque: 1e9\n  control_steps: 5\n")
    result = run(
        "simulate", "--serpenoid", "0.5,0.25,0.31416,0.7,1.5708", "--config", good, "--json"
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["physics"]["max_torque"] == 1e9


def test_workers_and_sizes_beyond_the_machine_are_refused(tmp_path):
    limit = 4 * len(os.sched_getaffinity(0))  # the documented 4 per core snakegp may use
    out = tmp_path / "e"
    for command in (
        ("evolve", "--config", SMOKE, "--out", out, "--quiet"),
        ("reproduce", "--config", SMOKE, "--out", out, "--quiet"),
        ("evolve", "--config", SMOKE, "--out", out, "--quiet", "--dask", "local"),
    ):
        one_line_error(run(*command, "--workers", limit + 1), f"at most {limit} local worker")
        assert not out.exists()
    one_line_error(
        run("bench", "--workers", f"1,{limit + 1}", "--dask", "none"),
        f"at most {limit} local worker",
    )
    one_line_error(run("bench", "--workers", "100000", "--dask", "none"), "local worker")
    one_line_error(run("bench", "--programs", "99999999999"), "--programs must be in 1..")
    one_line_error(run("bench", "--evolve-population", "1"), "--evolve-population")
    one_line_error(run("bench", "--evolve-generations", "99999999999"), "--evolve-generations")


# -- files that are not what they say ----------------------------------------------------


def test_files_not_in_utf8_name_their_encoding(tmp_path):
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("name: évolution\n".encode("latin-1"))
    one_line_error(run("simulate", "--serpenoid", "0,0,0,0,0", "--config", latin), "UTF-8")
    utf16 = tmp_path / "utf16.yaml"
    utf16.write_bytes("name: x\n".encode("utf-16"))
    one_line_error(run("simulate", "--serpenoid", "0,0,0,0,0", "--config", utf16), "UTF-16")
    genotype = tmp_path / "g.sexp"
    genotype.write_bytes("horizontal: time\nvertical: time\n".encode("utf-16"))
    one_line_error(run("simulate", "--program", genotype), "UTF-16", "UTF-8")


def test_an_alias_bomb_is_refused_without_expanding_it(tmp_path):
    # Under a known key, 12 levels of 9 references each: 9^13 items once expanded.
    levels = ['&a ["x","x","x","x","x","x","x","x","x"]']
    for i in range(1, 13):
        refs = ",".join(f"*{chr(96 + i)}" for _ in range(9))
        levels.append(f"&{chr(97 + i)} [{refs}]")
    bomb = config_file(tmp_path / "bomb.yaml", "seed: [" + ", ".join(levels) + "]\n")
    line = one_line_error(run("simulate", "--serpenoid", "0,0,0,0,0", "--config", bomb), "aliases")
    assert len(line) < 300


def test_duplicate_yaml_keys_are_refused(tmp_path):
    twice = config_file(tmp_path / "twice.yaml", "seed: 1\nruns: 2\nseed: 3\n")
    one_line_error(
        run("evolve", "--config", twice, "--out", tmp_path / "x", "--quiet"),
        "'seed' twice",
        "line 3",
    )


@pytest.mark.parametrize("text", ["? [a, b]\n: 1\n", "notes:\n  ? {x: 1}\n  : 2\n"])
def test_a_complex_yaml_key_is_one_line(tmp_path, text):
    config = tmp_path / "c.yaml"
    config.write_text(SMOKE.read_text() + text)
    one_line_error(
        run("evolve", "--config", config, "--out", tmp_path / "e", "--quiet"), "not a name"
    )
    one_line_error(
        run("simulate", "--serpenoid", "0.5,0.25,0.3,0.7,1.5", "--config", config), "not a name"
    )
    assert not (tmp_path / "e").exists()


def test_config_keys_need_not_be_strings_to_fail_cleanly(tmp_path):
    config = tmp_path / "c.yaml"
    data = yaml.safe_load(SMOKE.read_text())
    data[7] = "seven"
    config.write_text(yaml.safe_dump(data))
    one_line_error(run("evolve", "--config", config, "--out", tmp_path / "e", "--quiet"))


def test_reproduce_refuses_a_pipeline_config_that_is_not_yaml(tmp_path):
    out = tmp_path / "p"
    out.mkdir()
    (out / "config.yaml").write_text("{{{")
    one_line_error(run("reproduce", "--config", SMOKE, "--out", out, "--quiet"), "not valid YAML")
    assert sorted(p.name for p in out.iterdir()) == ["config.yaml"]


def test_a_resume_needs_no_source_and_a_summary_names_unfinished_runs(healthy, tmp_path):
    # A sweep keeps what it took from the healthy experiment: resuming needs none of it.
    out = tmp_path / "a"
    args = ["--damaged", "2", "--from", healthy, "--config", SMOKE, "--out", out, "--quiet"]
    assert run("adapt", *args, "--workers", "1").exit_code == 0
    gone = healthy.rename(tmp_path / "moved")
    result = run("adapt", "--from", healthy, "--out", out, "--resume", "--quiet")
    assert result.exit_code == 0, result.output
    gone.rename(healthy)
    # In a directory without a store (made by hand), an unfinished run of its summary is
    # skipped; a summary with none finished says so.
    for name in ("store.sqlite", "store.sqlite-wal", "store.sqlite-shm"):
        (healthy / name).unlink(missing_ok=True)
    summary = json.loads((healthy / "summary.json").read_text())
    for r in summary["runs"]:
        r.pop("best_fitness")
    (healthy / "summary.json").write_text(json.dumps(summary))
    one_line_error(run("learn-grammar", "--from", healthy, "-q"), "is that run finished?")


# -- commands and the command line -------------------------------------------------------


def test_repeated_damaged_segments_are_refused(tmp_path):
    one_line_error(
        run("simulate", "--serpenoid", "0.5,0.25,0.3,0.7,1.5", "--segments", "3,3"),
        "--segments",
        "twice",
    )


HORIZONTAL, VERTICAL = "(sin time)", "(* 0.5 segment_id)"


@pytest.mark.parametrize(
    "command, extra",
    [("simulate", []), ("replay", ["--out", "gait.gif"]), ("analyze", ["--out", "analysis"])],
)
def test_damaged_names_a_count_only_in_adapt(tmp_path, command, extra):
    """--damaged is adapt's count of damaged segments; segment indices are --segments."""
    extra = [str(tmp_path / e) if e in ("gait.gif", "analysis") else e for e in extra]
    given = ["--horizontal", HORIZONTAL, "--vertical", VERTICAL, "--config", SMOKE, *extra]
    line = one_line_error(
        run(command, *given, "--damaged", "3,7"),
        f"{command}: --damaged is a count",
        "--segments 3,7",
    )
    assert "adapt" in line
    assert list(tmp_path.iterdir()) == []  # refused before anything was simulated or written
    assert run(command, *given, "--segments", "3,7").exit_code == 0


@pytest.mark.parametrize(
    "args",
    [
        ["evolve", "--bogus"],
        ["nosuch"],
        ["simulate", "--fps"],
        ["adapt", "--out", "x"],
        ["evolve", "--runs", "three"],
    ],
)
def test_usage_errors_are_one_line(args):
    one_line_error(run(*args))


def test_no_arguments_prints_the_help():
    result = run()
    assert result.exit_code == 0
    assert "Usage:" in result.stdout and "Error" not in result.output


def test_bench_checks_its_out_before_timing(tmp_path):
    one_line_error(
        run(
            "bench",
            "--out",
            tmp_path / "none" / "b.json",
            "--programs",
            "1",
            "--dask",
            "none",
            "--workers",
            "1",
        ),
        "no directory",
    )


def test_force_refuses_to_delete_a_users_files(healthy):
    (healthy / "my-notes.txt").write_text("mine")
    before = tree_snapshot(healthy)
    one_line_error(
        run("evolve", "--config", SMOKE, "--out", healthy, "--force", "--quiet"), "my-notes.txt"
    )
    assert tree_snapshot(healthy) == before


def test_report_restores_a_deleted_best_of_run_file(healthy):
    xml = healthy / "best" / "run-00.xml"
    text = xml.read_text()
    xml.unlink()
    result = run("report", healthy)
    assert result.exit_code == 0, result.output
    assert xml.read_text() == text
    summary = json.loads((healthy / "summary.json").read_text())
    assert all((healthy / r["best_xml"]).is_file() for r in summary["runs"])


def _children(pid: int) -> set[int]:
    out = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.add(int(entry))
    return out


def _long_config(tmp_path):
    data = yaml.safe_load(SMOKE.read_text())
    data["evolution"].update(max_generations=40, stagnation_generations=40, target_fitness=1e9)
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _wait_for(predicate, seconds: float = 120) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_says_how_to_resume(tmp_path):
    out = tmp_path / "x"
    cmd = [
        sys.executable,
        "-m",
        "snakegp.main",
        "evolve",
        "--config",
        str(_long_config(tmp_path)),
        "--out",
        str(out),
        "--workers",
        "1",
        "--quiet",
    ]
    # A shell without job control starts background jobs with SIGINT ignored, and
    # the child would inherit that: give it the default disposition, as a terminal does.
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint
    )
    assert _wait_for(lambda: committed_generations(out) >= 1)
    proc.send_signal(signal.SIGINT)
    _stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "--resume" in stderr and str(out) in stderr
    assert "Traceback" not in stderr


def test_workers_end_with_a_killed_driver(tmp_path):
    out = tmp_path / "x"
    cmd = [
        sys.executable,
        "-m",
        "snakegp.main",
        "evolve",
        "--config",
        str(_long_config(tmp_path)),
        "--out",
        str(out),
        "--workers",
        "2",
        "--quiet",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert _wait_for(lambda: len(_children(proc.pid)) >= 2 and committed_generations(out) >= 1)
    workers = _children(proc.pid)
    proc.kill()
    proc.wait()
    assert _wait_for(
        lambda: not any(os.path.exists(f"/proc/{w}") and _alive(w) for w in workers), 30
    ), "worker processes outlived their driver"


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False
