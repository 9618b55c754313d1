"""Every figure writes a readable PNG and a well-formed SVG, atomically."""

from __future__ import annotations

import errno
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from matplotlib.figure import Figure

from snakebot.analysis._save import output_paths
from snakebot.analysis.figures import (
    Panel,
    adaptation_figure,
    contact_traces_figure,
    convergence_figure,
    gait_top_view,
    panel_from_runs,
)
from snakebot.errors import OutputError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def check_written(paths: list[Path], stem: Path) -> tuple[int, int]:
    """Both files exist and parse; nothing else (no temp file) is left beside them."""
    assert [p.name for p in paths] == [f"{stem.name}.png", f"{stem.name}.svg"]
    png, svg = paths
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    image = matplotlib.image.imread(png)
    assert image.ndim == 3 and image.shape[0] > 0 and image.shape[1] > 0
    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg")
    assert len(list(root.iter())) > 10  # something was drawn
    leftovers = [p for p in stem.parent.iterdir() if p.name.endswith(".tmp")]
    assert leftovers == []
    return image.shape[0], image.shape[1]


def test_output_paths():
    assert output_paths("out/fig2a") == [Path("out/fig2a.png"), Path("out/fig2a.svg")]
    assert output_paths("out/fig2a.png") == output_paths("out/fig2a")
    assert output_paths("fig2.a")[0] == Path("fig2.a.png")


def test_convergence_figure(tmp_path):
    curves = {
        "run 0": [10.0, 40.0, 80.0, 101.0],
        "run 1": [5.0, 20.0],
        "run 2": np.linspace(0, 90, 31),
    }
    stem = tmp_path / "nested" / "fig2a"  # the directory is created
    height, width = check_written(convergence_figure(curves, stem), stem)
    assert width > height > 100
    stem2 = tmp_path / "fig2a_no_target"
    check_written(convergence_figure({"only": [1.0]}, stem2, title="", target=None), stem2)
    with pytest.raises(ValueError):
        convergence_figure({}, tmp_path / "x")
    with pytest.raises(ValueError):
        convergence_figure({"empty": []}, tmp_path / "x")


def test_convergence_figure_of_many_runs_has_one_legend_entry_for_them(tmp_path, monkeypatch):
    import snakebot.analysis.figures as figures

    saved = []
    real = figures.save_figure
    monkeypatch.setattr(
        figures, "save_figure", lambda fig, stem: saved.append(fig) or real(fig, stem)
    )
    curves = {f"run {i}": np.linspace(i, 50 + i, 5 + i % 4) for i in range(15)}
    check_written(convergence_figure(curves, tmp_path / "many"), tmp_path / "many")
    (legend,) = saved[0].legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert labels == ["median of 15 runs", "interquartile range", "target (100)", "each run"]


def test_gait_top_view_of_the_reference_gait(tmp_path, reference_recording, physics):
    stem = tmp_path / "fig2b"
    paths = gait_top_view(
        reference_recording.trajectory,
        physics.radius,
        stem,
        damaged=(3, 7, 11),
        title="reference sidewinding",
    )
    check_written(paths, stem)
    # damaged segments, and only they, are edged in red
    assert "#d62728" in paths[1].read_text()
    healthy = gait_top_view(reference_recording.trajectory, physics.radius, tmp_path / "healthy")
    assert "#d62728" not in healthy[1].read_text()


def test_gait_top_view_of_tiny_synthetic_data(tmp_path):
    traj = np.zeros((3, 2, 3))
    traj[:, 1, 0] = 0.1
    traj[2] += 0.05
    stem = tmp_path / "tiny"
    check_written(gait_top_view(traj, 0.05, stem, every=1), stem)
    check_written(gait_top_view(traj[:1, :, :2], 0.05, stem, every=5), stem)  # one frame, x-y only
    with pytest.raises(ValueError, match="damaged"):
        gait_top_view(traj, 0.05, stem, damaged=(2,))
    with pytest.raises(ValueError):
        gait_top_view(traj, 0.0, stem)
    with pytest.raises(ValueError):
        gait_top_view(traj[:, :, 0], 0.05, stem)
    with pytest.raises(ValueError, match="dt"):
        gait_top_view(traj, 0.05, stem, dt=0.0)


def test_contact_traces_figure(tmp_path, reference_recording, zero_recording, physics):
    for name, rec in (("ref", reference_recording), ("zero", zero_recording)):
        stem = tmp_path / f"fig3b_{name}"
        check_written(
            contact_traces_figure(rec.trajectory, rec.ground_contacts, physics.radius, stem), stem
        )


def _panel(label: str, rng: np.random.Generator, runs: int = 5, gens: int = 6) -> Panel:
    g = np.arange(gens)
    return Panel(
        label,
        g,
        {
            "G": 0.5 + 0.08 * g + rng.normal(0, 0.03, (runs, gens)),
            "G*": 0.55 + 0.09 * g + rng.normal(0, 0.03, (runs, gens)),
        },
    )


def test_adaptation_figure_four_panels(tmp_path):
    rng = np.random.default_rng(0)
    panels = [_panel(f"{d} segments", rng) for d in (1, 2, 4, 8)]
    stem = tmp_path / "fig8"
    h4, w4 = check_written(adaptation_figure(panels, stem), stem)
    stem1 = tmp_path / "fig8_one"
    h1, w1 = check_written(adaptation_figure(panels[:1], stem1), stem1)
    assert w4 > 2 * w1  # side by side


def test_adaptation_figure_bootstrap_is_reproducible(tmp_path):
    panels = [_panel("1 segment", np.random.default_rng(1))]
    a = adaptation_figure(panels, tmp_path / "a", method="bootstrap")
    b = adaptation_figure(panels, tmp_path / "b", method="bootstrap", rng=np.random.default_rng(0))
    check_written(a, tmp_path / "a")
    assert a[0].read_bytes() == b[0].read_bytes()
    assert a[1].read_bytes() == b[1].read_bytes()


def test_adaptation_figure_with_single_runs_and_missing_values(tmp_path):
    runs = np.array([[0.5, 0.7, np.nan], [0.6, 0.8, 0.9]])
    panel = Panel("2 segments", [0, 1, 2], {"G": runs, "G*": [0.6, 0.9, 1.0]})  # one G* run
    stem = tmp_path / "sparse"
    check_written(adaptation_figure([panel], stem), stem)
    built = panel_from_runs("ragged", {"G": [[0.5, 0.9], [0.4]], "G*": [[0.6, 0.7, 1.0]]})
    assert built.arms["G"].shape == (2, 3) and list(built.generations) == [0, 1, 2]
    check_written(adaptation_figure([built], stem), stem)


def test_panel_validation():
    with pytest.raises(ValueError, match="expected"):
        Panel("bad", [0, 1, 2], {"G": np.ones((3, 2))})
    with pytest.raises(ValueError, match="no arms"):
        Panel("bad", [0, 1], {})
    with pytest.raises(ValueError):
        adaptation_figure([], Path("unused"))


def test_figures_are_byte_for_byte_reproducible(tmp_path, reference_recording, physics):
    traj = reference_recording.trajectory[:40]
    a = gait_top_view(traj, physics.radius, tmp_path / "a")
    b = gait_top_view(traj, physics.radius, tmp_path / "b")
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]


def test_a_failed_write_leaves_the_old_file_and_no_temp_file(tmp_path, monkeypatch):
    stem = tmp_path / "fig"
    old = convergence_figure({"run": [1.0, 2.0]}, stem)
    before = [p.read_bytes() for p in old]

    def broken_savefig(self, fname, **kwargs):
        fname.write(b"half a fi")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", broken_savefig)
    with pytest.raises(OutputError, match="no space left on .* while writing .*fig.png"):
        convergence_figure({"run": [3.0, 4.0]}, stem)
    assert [p.read_bytes() for p in old] == before
    assert sorted(os.listdir(tmp_path)) == ["fig.png", "fig.svg"]
