"""The figures as rendered: pixel sizes, legends off the data, track lines in their colour.

Each test renders one figure to PNG in tmp_path and keeps the matplotlib Figure it
was drawn on (by wrapping ``save_figure``). Figures are drawn at the resolution they
are saved at (``_save.DPI``), so window extents after ``fig.canvas.draw()`` are
pixel positions in the PNG, counted from its bottom left corner.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from snakebot.analysis import figures
from snakebot.analysis._save import DPI
from snakebot.analysis.figures import (
    TRACK_COLOR,
    Panel,
    adaptation_figure,
    contact_traces_figure,
    convergence_figure,
    gait_top_view,
)
from snakebot.analysis.stats import carry_forward
from snakebot.analysis.tracks import contact_tracks


@pytest.fixture
def drawn(monkeypatch) -> list[Figure]:
    """The figures saved while the test runs, in order."""
    saved: list[Figure] = []
    real = figures.save_figure

    def keep(fig: Figure, path_stem: Path | str) -> list[Path]:
        saved.append(fig)
        return real(fig, path_stem)

    monkeypatch.setattr(figures, "save_figure", keep)
    return saved


def rendered(fig: Figure, png: Path) -> np.ndarray:
    """The PNG as an (rows, columns, RGB) float array, after checking its size."""
    image = matplotlib.image.imread(png)[:, :, :3]
    width, height = fig.get_size_inches()
    assert image.shape[:2] == (round(height * DPI), round(width * DPI))
    fig.canvas.draw()  # the extents below are those of the saved picture
    return image


def overlap(a: Bbox, b: Bbox) -> float:
    """Area (pixels) that two boxes share."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(w, 0.0) * max(h, 0.0)


def check_legend_off_the_data(fig: Figure) -> Bbox:
    """The figure has one legend; it is inside the picture and off every axes."""
    (legend,) = fig.legends
    box = legend.get_window_extent()
    inside = fig.bbox
    assert inside.x0 - 0.5 <= box.x0 and box.x1 <= inside.x1 + 0.5  # not cut off
    assert inside.y0 - 0.5 <= box.y0 and box.y1 <= inside.y1 + 0.5
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        assert overlap(box, ax.get_window_extent()) == 0.0
    return box


def colour_share(image: np.ndarray, xy: np.ndarray, colour: str, tol: float = 0.08) -> float:
    """Share of the display points ``xy`` whose pixel has ``colour``."""
    rows = np.round(image.shape[0] - xy[:, 1]).astype(int)
    cols = np.round(xy[:, 0]).astype(int)
    inside = (rows >= 0) & (rows < image.shape[0]) & (cols >= 0) & (cols < image.shape[1])
    assert inside.all()
    pixels = image[rows, cols]
    return float(np.mean(np.all(np.abs(pixels - np.array(to_rgb(colour))) < tol, axis=1)))


def test_convergence_figure_as_rendered(tmp_path, drawn):
    curves = {
        "run-00": [10.0, 40.0, 80.0, 101.0],  # reached the target: stopped early
        "run-01": [5.0, 20.0, 20.0, 35.0, 50.0, 60.0, 60.0, 70.0],
        "run-02": list(np.linspace(0, 90, 12)),
        "run-03": [30.0, 30.0, 45.0, 45.0, 60.0, 75.0],
    }
    png, _svg = convergence_figure(curves, tmp_path / "fig2a")
    (fig,) = drawn
    image = rendered(fig, png)
    assert image.shape[:2] == (630, 1140)  # 7.6 x 4.2 inches at 150 dpi
    (ax,) = fig.axes
    assert ax.get_xlabel() == "Generation"
    assert "100 = " in ax.get_ylabel()
    check_legend_off_the_data(fig)
    lines = {line.get_label(): line for line in ax.get_lines()}
    for key, curve in curves.items():  # every run is a step line, thin and light
        run = lines[key]
        assert run.get_drawstyle() == "steps-post"
        assert run.get_linewidth() < 1.5 and run.get_alpha() < 1.0
        np.testing.assert_allclose(run.get_ydata(), curve)
    (median,) = [line for key, line in lines.items() if key.startswith("median")]
    assert median.get_drawstyle() == "steps-post"
    stacked = carry_forward(curves.values())  # run-00 carried at 101 to generation 11
    np.testing.assert_allclose(median.get_ydata(), np.median(stacked, axis=0))
    (band,) = [c for c in ax.collections if c.get_label() == "interquartile range"]
    vertices = band.get_paths()[0].vertices
    assert vertices[:, 1].max() == pytest.approx(np.percentile(stacked, 75, axis=0).max())
    assert vertices[:, 1].min() == pytest.approx(np.percentile(stacked, 25, axis=0).min())
    (target,) = [line for key, line in lines.items() if key.startswith("target")]
    assert list(target.get_ydata()) == [100.0, 100.0]


def test_top_view_as_rendered(tmp_path, drawn, smoke_reference_recording, physics):
    rec = smoke_reference_recording
    png, _svg = gait_top_view(
        rec.trajectory, physics.radius, tmp_path / "fig2b", damaged=(3, 7), dt=0.05, title="t"
    )
    (fig,) = drawn
    image = rendered(fig, png)
    assert image.shape[1] == 900  # 6 inches wide
    (ax,) = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")
    legend = check_legend_off_the_data(fig)
    for artist in [*ax.collections, *ax.get_lines()]:  # the bodies and the centre of mass
        assert overlap(legend, artist.get_window_extent()) == 0.0
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "body at step 60 (3 s)" in texts and "damaged segment" in texts
    # the centre of mass trail is black where it is drawn (on top of the bodies)
    com = rec.trajectory[::10, :, :2].mean(axis=1)
    assert colour_share(image, ax.transData.transform(com), "black", tol=0.25) == 1.0


def test_contact_traces_as_rendered(tmp_path, drawn, reference_recording, physics):
    rec = reference_recording
    png, _svg = contact_traces_figure(
        rec.trajectory, rec.ground_contacts, physics.radius, tmp_path / "fig3b"
    )
    (fig,) = drawn
    image = rendered(fig, png)
    (ax,) = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")
    check_legend_off_the_data(fig)
    tracks = contact_tracks(rec.trajectory, rec.ground_contacts)
    title = fig.legends[0].get_title().get_text()
    found = re.fullmatch(r"(\d+) tracks at (\d+)° to the direction of travel", title)
    assert found is not None and int(found[1]) == len(tracks) >= 8
    assert 53 <= int(found[2]) <= 58
    # each track is a straight line: drawn from end to end, in the track colour, over
    # the grey contact points (a crossing of the centre-of-mass path may hide a sample)
    track_lines = [line for line in ax.get_lines() if len(line.get_xdata()) == 2]
    assert len(track_lines) == len(tracks)
    grey = [line for line in ax.get_lines() if line.get_label() == "segment on the ground"]
    assert all(line.get_zorder() > grey[0].get_zorder() for line in track_lines)
    for track in tracks:
        (x0, y0), (x1, y1) = track.line()
        along = np.linspace(0.1, 0.9, 25)[:, None]
        points = np.array([x0, y0]) + along * np.array([x1 - x0, y1 - y0])
        assert colour_share(image, ax.transData.transform(points), TRACK_COLOR) >= 0.9
        # and it is not a thick smear: one track width (~5 pixels) off the line is not blue
        normal = np.array([-(y1 - y0), x1 - x0]) / np.hypot(x1 - x0, y1 - y0)
        beside = ax.transData.transform(points) + 8.0 * normal
        assert colour_share(image, beside, TRACK_COLOR) < 0.5


def test_contact_traces_without_tracks(tmp_path, drawn, zero_recording, physics):
    rec = zero_recording
    png, _svg = contact_traces_figure(
        rec.trajectory, rec.ground_contacts, physics.radius, tmp_path / "fig3b_zero"
    )
    (fig,) = drawn
    image = rendered(fig, png)
    check_legend_off_the_data(fig)
    assert fig.legends[0].get_title().get_text() == "no tracks"
    blue = np.all(np.abs(image - np.array(to_rgb(TRACK_COLOR))) < 0.08, axis=2)
    assert blue.sum() == 0


@pytest.mark.parametrize("levels", [(1, 2, 4, 8), (1,)])
def test_adaptation_figure_as_rendered(tmp_path, drawn, levels):
    rng = np.random.default_rng(0)
    g = np.arange(8)
    panels = [
        Panel(
            f"{d} segments",
            g,
            {
                "G": 0.5 + 0.05 * g + rng.normal(0, 0.03, (5, g.size)),
                "G*": 0.55 + 0.06 * g + rng.normal(0, 0.03, (4 if d == 8 else 5, g.size)),
            },
        )
        for d in levels
    ]
    png, _svg = adaptation_figure(panels, tmp_path / "fig8")
    (fig,) = drawn
    image = rendered(fig, png)
    assert image.shape[1] == round((0.6 + 3.0 * len(levels)) * DPI)
    assert len(fig.axes) == len(levels)
    legend = check_legend_off_the_data(fig)
    assert legend.y1 < min(ax.get_window_extent().y0 for ax in fig.axes)  # below the panels
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts[0].startswith("G: mean, 95% CI (n=5)")
    assert texts[1].endswith("(n=4-5)" if 8 in levels else "(n=5)")
    assert fig.axes[0].get_ylabel().startswith("$F_d / F_h$")
    assert all(ax.get_xlabel() == "Generation" for ax in fig.axes)
