"""`snakegp report DIR --html`: one self-contained page, checked in headless Chromium."""

from __future__ import annotations

import json
import re
from html import escape
from pathlib import Path

from headless import invoke, render

from snakebot.report.html import _SCRIPT, embedded_figures, figures_by_run


def figure_stems(directory: Path) -> set[Path]:
    return {p.with_suffix("") for p in (directory / "figures").rglob("*.png")} | {
        p.with_suffix("") for p in (directory / "figures").rglob("*.svg")
    }


def assert_self_contained(page: str) -> None:
    sources = re.findall(r'<img\b[^>]*\bsrc="([^"]*)"', page)
    assert sources and all(s.startswith("data:image/") for s in sources)
    for outside in ("<link", "@import", "url(", 'src="http', "href=", "<iframe"):
        assert outside not in page, outside
    assert page.count("<script>") == 1 and "<script src" not in page


def test_evolve_page_renders_with_figures_animations_and_programs(evolve_report):
    out = evolve_report["dir"]
    page_path = out / "report.html"
    page = page_path.read_text()
    assert_self_contained(page)
    summary = json.loads((out / "summary.json").read_text())
    keys = [r["key"] for r in summary["runs"]]
    gifs = sorted((out / "animations").glob("*.gif"))
    assert [g.stem for g in gifs] == keys  # rendered for every best-of-run
    assert (out / "gait-analysis.json").is_file()
    assert (out / "figures" / "gait").is_dir()
    expected_images = len(figure_stems(out)) + len(gifs)

    rendered = render(page_path)
    assert rendered.body_attribute("data-rendered") == "ok", rendered.dom[-2000:]
    assert rendered.body_attribute("data-images") == str(expected_images)
    assert rendered.body_attribute("data-images-loaded") == str(expected_images)
    assert rendered.console == []
    for key in keys:
        assert f'id="{key}"' in rendered.dom
    programs = (out / "programs.md").read_text()
    for line in programs.splitlines():
        if line.startswith(("S-expression  ", "infix         ", "simplified    ")):
            assert escape(line[14:], quote=False) in rendered.dom, line
    manifest = json.loads((out / "manifest.json").read_text())
    for value in (manifest["git_commit"], manifest["ode_version"], "control_dt"):
        assert value in rendered.dom


def test_adapt_page_has_the_recovery_tables(adapt_report):
    out = adapt_report["dir"]
    page_path = out / "report.html"
    assert not (out / "animations").exists()  # --no-animations
    assert not (out / "gait-analysis.json").exists()
    page = page_path.read_text()
    assert_self_contained(page)
    rendered = render(page_path)
    assert rendered.body_attribute("data-rendered") == "ok"
    assert rendered.body_attribute("data-images") == str(len(figure_stems(out)))
    assert rendered.console == []
    assert "<th>paper G final</th>" in rendered.dom  # the recovery table, with the paper's
    assert ">0.94</td>" in rendered.dom and ">0.96</td>" in rendered.dom
    assert "<th>p final</th>" in rendered.dom and "<th>A12 final</th>" in rendered.dom
    # the paired tests with their power, and the mechanism diagnostics
    assert "<th>Wilcoxon p final</th>" in rendered.dom
    assert "<th>MDD final, 20 pairs</th>" in rendered.dom
    assert "<th>LLR gen 0 mean</th>" in rendered.dom
    assert "<th>final best made by</th>" in rendered.dom
    # an 800-pixel window: the wide tables scroll inside the page, the page does not
    assert rendered.body_attribute("data-page-overflow") == "false"
    assert "Not results" in rendered.dom  # the smoke config is purpose: test
    for arm in ("G", "Gstar"):
        assert f'id="d2-{arm}-run-00"' in rendered.dom


def test_the_check_sees_a_broken_image_and_console_errors(tmp_path):
    """The page's script and this harness can fail: a broken image, an uncaught error."""
    page = tmp_path / "broken.html"
    page.write_text(
        f"<!DOCTYPE html><html><head><script>{_SCRIPT}</script></head><body>"
        '<img src="data:image/png;base64,AAAA" alt="broken">'
        "<script>console.error('boom'); notDefined();</script></body></html>"
    )
    rendered = render(page)
    assert rendered.body_attribute("data-rendered") == "failed"
    assert rendered.body_attribute("data-images") == "1"
    assert rendered.body_attribute("data-images-loaded") == "0"
    assert any("boom" in line for line in rendered.console)
    assert any("Uncaught ReferenceError" in line for line in rendered.console)


def test_figures_are_embedded_once_and_go_with_their_run(tmp_path):
    figures = tmp_path / "figures"
    (figures / "gait").mkdir(parents=True)
    for name in [
        "convergence.png",
        "convergence.svg",
        "gait-run-01.png",
        "only.svg",
        "gait/run-01-loop.png",
        "gait/run-010-loop.png",
        ".hidden.png",
        "notes.txt",
    ]:
        (figures / name).write_bytes(b"x")
    chosen = embedded_figures(tmp_path)
    names = [str(p.relative_to(figures)) for p in chosen]
    assert names == [
        "convergence.png",
        "gait-run-01.png",
        "only.svg",
        "gait/run-01-loop.png",
        "gait/run-010-loop.png",
    ]
    by_run, general = figures_by_run(chosen, ["run-00", "run-01"])
    assert [p.name for p in by_run["run-01"]] == ["gait-run-01.png", "run-01-loop.png"]
    assert [p.name for p in general] == ["convergence.png", "only.svg", "run-010-loop.png"]


def test_user_errors_are_one_line(tmp_path):
    missing = invoke("report", tmp_path / "nothing", "--html")
    assert missing.exit_code == 2
    assert missing.output.strip().count("\n") == 0 and "no such experiment" in missing.output
    empty = invoke("report", tmp_path, "--html")
    assert empty.exit_code == 2 and "holds no experiment" in empty.output
    assert not (tmp_path / "report.html").exists()


def test_adapt_animations_only_for_the_best_run_of_each_arm(adapt_report, tmp_path):
    import shutil

    from snakebot.experiments.best_of_run import showcase_runs
    from snakebot.report.media import ANIMATIONS_DIR, ensure_media
    from snakebot.store.directory import ExperimentDir

    copy = tmp_path / "adapt"
    shutil.copytree(adapt_report["dir"], copy)
    exp = ExperimentDir.open(copy)
    runs = exp.store.finished_runs()
    chosen = showcase_runs(exp)
    groups = {(len(r.damaged), r.arm) for r in runs}
    assert len(runs) > len(chosen) == len(groups)
    for run in chosen:
        group = [r for r in runs if r.arm == run.arm]
        assert run.best_fitness == max(r.best_fitness for r in group)
    assert ensure_media(exp) == []
    gifs = sorted(p.stem for p in (copy / ANIMATIONS_DIR).glob("*.gif"))
    assert gifs == sorted(r.key for r in chosen)
