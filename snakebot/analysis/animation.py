"""An animation of one recorded trial: the body from above and from the side, as GIF or MP4.

A still figure (Fig. 2b/c) shows where the body went; an animation shows how it
moved: which segments touch the ground, how the body rolls, how damaged
segments drag. Drawing uses matplotlib's Agg backend only (no display, no
OpenGL); GIFs are written by Pillow, MP4s by ffmpeg (the system's, or the one of
the ``imageio-ffmpeg`` package).
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # no display, whatever the caller's environment says

import numpy as np  # noqa: E402
from matplotlib.animation import AbstractMovieWriter, FFMpegWriter, PillowWriter  # noqa: E402
from matplotlib.artist import Artist  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.backend_bases import RendererBase  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from PIL import Image  # noqa: E402

from snakebot.errors import MediaError  # noqa: E402
from snakebot.physics import STATIONARY_DISPLACEMENT_M  # noqa: E402

#: Fill colour of a working segment, and of a damaged one (its joint is limp).
SEGMENT_COLOR = "#1f77b4"
DAMAGED_COLOR = "#d62728"
#: Edge of the head (segment 0), so the body's orientation is visible.
HEAD_EDGE = "black"
#: The file types an animation can be written as.
SUFFIXES = (".gif", ".mp4")
_FIGURE_WIDTH_IN = 8.0
#: Roughly what the tick labels and the axis label take of the figure's width.
_AXES_MARGIN_IN = 0.9


@dataclass(frozen=True)
class AnimationInfo:
    """What was written: the file, its number of frames, its size in pixels and its rate."""

    path: Path
    frames: int
    width: int
    height: int
    fps: int


def ffmpeg_path() -> str | None:
    """The ffmpeg executable: the one on PATH, else imageio-ffmpeg's, else None."""
    found = shutil.which("ffmpeg")
    if found:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError:  # the package is there but has no binary for this platform
        return None


def frame_steps(steps: int, max_frames: int) -> np.ndarray:
    """The steps shown: ``min(steps, max_frames)`` evenly spread, first and last included."""
    if steps < 1:
        raise ValueError(f"a trajectory needs at least one step, got {steps}")
    if max_frames < 1:
        raise ValueError(f"max_frames must be >= 1, got {max_frames}")
    count = min(steps, max_frames)
    # floor(x + 1/2), not np.round: round-half-to-even could map two points to one step
    return np.floor(np.linspace(0, steps - 1, count) + 0.5).astype(int)


def _check_inputs(
    trajectory: np.ndarray,
    ground_contacts: np.ndarray | None,
    damaged: Sequence[int],
    dt: float,
    radius: float,
    fps: int,
) -> tuple[np.ndarray, np.ndarray | None, tuple[int, ...]]:
    traj = np.asarray(trajectory, dtype=np.float64)
    if traj.ndim != 3 or traj.shape[2] != 3 or traj.shape[0] < 1 or traj.shape[1] < 1:
        raise ValueError(f"trajectory must have shape (steps, segments, 3), got {traj.shape}")
    if not np.isfinite(traj).all():
        raise ValueError("trajectory has non-finite positions")
    contacts = None
    if ground_contacts is not None:
        contacts = np.asarray(ground_contacts, dtype=bool)
        if contacts.shape != traj.shape[:2]:
            raise ValueError(
                f"ground_contacts must have shape {traj.shape[:2]}, got {contacts.shape}"
            )
    segments = traj.shape[1]
    bad = tuple(sorted({int(s) for s in damaged}))
    for s in bad:
        if not 0 <= s < segments:
            raise ValueError(f"damaged segment {s} out of range 0..{segments - 1}")
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    if not radius > 0:
        raise ValueError(f"radius must be > 0, got {radius}")
    if fps < 1:
        raise ValueError(f"fps must be >= 1, got {fps}")
    return traj, contacts, bad


def check_animation_path(path: Path) -> str:
    """The file type of ``path`` (``.gif`` or ``.mp4``), or a MediaError saying why it
    cannot be written; cheap, so a command can check before it simulates."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise MediaError(
            f"cannot write an animation as '{suffix or '(no suffix)'}' ({path.name}): "
            f"use {' or '.join(SUFFIXES)}"
        )
    if suffix == ".mp4" and ffmpeg_path() is None:
        raise MediaError(
            "writing MP4 needs ffmpeg, which was not found: install it "
            "(apt-get install ffmpeg, or pip install imageio-ffmpeg) or write a .gif"
        )
    if path.is_dir():
        raise MediaError(f"{path} is a directory, not an animation file")
    return suffix


def _writer(suffix: str, fps: int) -> tuple[AbstractMovieWriter, dict[str, str]]:
    """The movie writer for a checked file type, and the rcParams it needs."""
    if suffix == ".gif":
        return _SharedPaletteGifWriter(fps=fps), {}
    ffmpeg = ffmpeg_path()
    assert ffmpeg is not None, "check_animation_path() first"
    return FFMpegWriter(fps=fps, codec="h264"), {"animation.ffmpeg_path": ffmpeg}


class _SharedPaletteGifWriter(PillowWriter):
    """Pillow's GIF writer, with every frame mapped onto the first frame's palette.

    Pillow would otherwise compute an adaptive palette per frame, which costs more
    than drawing the frame; the colours of a frame are those of the first one
    (same background, same segment colours), so one palette serves all.
    """

    def setup(self, fig: Figure, outfile: str | Path, dpi: float | None = None) -> None:
        super().setup(fig, outfile, dpi=dpi)
        self._paletted: list[Image.Image] = []
        self._palette: Image.Image | None = None

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        buffer = BytesIO()
        self.fig.savefig(buffer, **{**savefig_kwargs, "format": "rgba", "dpi": self.dpi})
        frame = Image.frombuffer("RGBA", self.frame_size, buffer.getvalue(), "raw", "RGBA", 0, 1)
        rgb = frame.convert("RGB")
        if self._palette is None:
            self._palette = rgb.quantize(colors=256)
        self._paletted.append(rgb.quantize(palette=self._palette, dither=Image.Dither.NONE))

    def finish(self) -> None:
        if not self._paletted:  # drawing failed before the first frame: keep its error
            return
        first, *rest = self._paletted
        first.save(
            self.outfile, save_all=True, append_images=rest, duration=int(1000 / self.fps), loop=0
        )


def _travel_axis(com_xy: np.ndarray) -> tuple[np.ndarray, str]:
    """Unit vector of the whole trial's centre-of-mass displacement, and an axis label."""
    move = com_xy[-1] - com_xy[0]
    length = float(np.hypot(*move))
    if length < STATIONARY_DISPLACEMENT_M:  # no travel axis: the side view uses x
        return np.array([1.0, 0.0]), "x (m)"
    heading = math.degrees(math.atan2(float(move[1]), float(move[0])))
    return move / length, f"along the travel direction, {heading:.0f}° from x (m)"


def _limits(values: np.ndarray, radius: float) -> tuple[float, float]:
    lo = float(values.min()) - radius
    hi = float(values.max()) + radius
    pad = max(radius, 0.05 * (hi - lo))
    return lo - pad, hi + pad


def _fit_panel(
    xlim: tuple[float, float],
    ylim: tuple[float, float],
    height_range: tuple[float, float],
    centre_y: bool,
) -> tuple[float, tuple[tuple[float, float], tuple[float, float]]]:
    """A panel's height (inches) at the figure's axes width, and limits widened to fill it.

    With equal aspect the height follows from the limits; when that is outside
    ``height_range`` the height is clamped and the shorter range widened (around
    its centre, or upwards from the ground for a side view), so the panel has no
    empty margins and every frame keeps the same limits.
    """
    axes_in = _FIGURE_WIDTH_IN - _AXES_MARGIN_IN
    xspan, yspan = xlim[1] - xlim[0], ylim[1] - ylim[0]
    height = min(max(axes_in * yspan / xspan, height_range[0]), height_range[1])
    want_yspan = xspan * height / axes_in
    if want_yspan > yspan:
        grow = want_yspan - yspan
        ylim = (ylim[0] - grow / 2, ylim[1] + grow / 2) if centre_y else (ylim[0], ylim[1] + grow)
    else:
        grow = yspan * axes_in / height - xspan
        xlim = (xlim[0] - grow / 2, xlim[1] + grow / 2)
    return height, (xlim, ylim)


def _clock_decimals(steps_shown: np.ndarray, dt: float) -> int:
    """Enough decimals that no two frames show the same time: Pillow would merge two
    identical GIF frames into one, and the animation would have fewer than reported."""
    if steps_shown.size < 2:
        return 2
    spacing = float(np.diff(steps_shown).min()) * dt
    return max(2, math.ceil(-math.log10(spacing) - 1e-9))


def _even_pixels(inches: float, dpi: int) -> int:
    """A pixel count that is even (H.264 in yuv420p needs even frame sizes)."""
    return max(2, 2 * round(inches * dpi / 2))


class _BodyPanel:
    """One view of the body: a circle per segment, the centre-of-mass trail so far."""

    def __init__(
        self,
        ax: Axes,
        positions: np.ndarray,  # (steps, segments, 2): the two plotted coordinates
        radius: float,
        colors: list[str],
        edges: list[str],
    ) -> None:
        self.positions = positions
        self.colors = np.array([to_rgba(c) for c in colors])
        self.com = positions.mean(axis=1)
        segments = positions.shape[1]
        diameters = np.full(segments, 2.0 * radius)
        self.circles = EllipseCollection(
            diameters,
            diameters,
            np.zeros(segments),
            units="xy",
            offsets=positions[0],
            offset_transform=ax.transData,
            facecolors=self.colors,
            edgecolors=edges,
            linewidths=1.2,
            zorder=3,
        )
        ax.add_collection(self.circles)
        (self.trail,) = ax.plot([], [], "-", color="black", lw=1.0, zorder=4)
        (self.centre,) = ax.plot([], [], "o", color="black", ms=4, zorder=5)

    def show(self, step: int, touching: np.ndarray | None) -> None:
        self.circles.set_offsets(self.positions[step])
        if touching is not None:  # on the ground: filled; in the air: hollow
            faces = self.colors.copy()
            faces[~touching] = (1.0, 1.0, 1.0, 1.0)
            self.circles.set_facecolor(faces)  # type: ignore[arg-type]  # stubs omit arrays
        self.trail.set_data(self.com[: step + 1, 0], self.com[: step + 1, 1])
        self.centre.set_data(self.com[step : step + 1, 0], self.com[step : step + 1, 1])


def _legend_handles(damaged: tuple[int, ...], contacts_shown: bool) -> list[Line2D]:
    def circle(face: str, edge: str, label: str) -> Line2D:
        return Line2D([], [], ls="", marker="o", ms=9, mfc=face, mec=edge, mew=1.2, label=label)

    handles = [
        circle(
            SEGMENT_COLOR, SEGMENT_COLOR, "segment" + (" on the ground" if contacts_shown else "")
        )
    ]
    if contacts_shown:
        handles.append(circle("white", SEGMENT_COLOR, "segment in the air"))
    if damaged:
        handles.append(
            circle(DAMAGED_COLOR, DAMAGED_COLOR, f"damaged: {', '.join(map(str, damaged))}")
        )
    handles.append(circle("white", HEAD_EDGE, "head"))
    handles.append(Line2D([], [], color="black", lw=1.0, marker="o", ms=4, label="centre of mass"))
    return handles


def _freeze_background(fig: Figure, axes: list[Axes], decorations: list[Artist | None]) -> None:
    """Render everything that never changes once, as a picture behind the moving artists.

    Drawing axes, ticks, labels and the legend costs most of a frame; after this,
    a frame draws the picture, the segments, the trails and the clock. The layout
    is computed once and fixed, so the axes stay where the picture shows them.
    """
    fig.canvas.draw()
    background = np.asarray(fig.canvas.buffer_rgba()).copy()  # type: ignore[attr-defined]
    fig.set_layout_engine(None)
    for ax in axes:
        ax.set_axis_off()  # no patch, spines, ticks or labels: they are in the picture
        ax.set_title("", loc="left")
    for artist in decorations:
        if artist is not None:
            artist.set_visible(False)
    fig.patch.set_visible(False)
    fig.add_artist(_Backdrop(background))


class _Backdrop(Artist):
    """A full-figure RGBA picture, copied to the canvas as it is (no resampling)."""

    def __init__(self, rgba: np.ndarray) -> None:
        super().__init__()
        self.rgba = np.ascontiguousarray(rgba[::-1])  # the renderer counts rows from the bottom
        self.set_zorder(-1)

    def draw(self, renderer: RendererBase) -> None:
        gc = renderer.new_gc()
        renderer.draw_image(gc, 0, 0, self.rgba)
        gc.restore()


def render_animation(
    trajectory: np.ndarray,
    *,
    dt: float,
    radius: float,
    path: Path,
    damaged: Sequence[int] = (),
    ground_contacts: np.ndarray | None = None,
    fps: int = 20,
    max_frames: int = 120,
    title: str = "",
    dpi: int = 80,
) -> AnimationInfo:
    """Write an animation of a trial to ``path`` (``.gif`` or ``.mp4``).

    ``trajectory`` is ``(steps, segments, 3)`` metres of segment centres, one row
    per control step of ``dt`` seconds (step 0 the start), as in
    :class:`snakebot.physics.Recording`; ``radius`` is the segments' sphere
    radius. Top: the body seen from above; bottom: seen from the side, along the
    whole trial's direction of travel. Damaged segments are drawn in
    :data:`DAMAGED_COLOR`; with ``ground_contacts`` a segment on the ground is
    filled and one in the air hollow. At most ``max_frames`` steps, evenly
    spread, are shown at ``fps`` frames per second. The axes are fixed over the
    trial. The file appears complete or not at all (MediaError for an unknown
    suffix or an MP4 without ffmpeg).
    """
    path = Path(path)
    traj, contacts, bad = _check_inputs(trajectory, ground_contacts, damaged, dt, radius, fps)
    steps_shown = frame_steps(traj.shape[0], max_frames)
    suffix = check_animation_path(path)
    writer, rc = _writer(suffix, fps)
    fig, panels, clock = _animation_figure(traj, radius, bad, contacts is not None, title, dpi)
    decimals = _clock_decimals(steps_shown, dt)

    def show(step: int) -> None:
        touching = None if contacts is None else contacts[step]
        for panel in panels:
            panel.show(step, touching)
        clock.set_text(f"t = {step * dt:.{decimals}f} s")

    _write_frames(fig, writer, rc, path, suffix, dpi, [int(s) for s in steps_shown], show)
    width_px, height_px = (round(v) for v in fig.get_size_inches() * dpi)
    return AnimationInfo(path, int(steps_shown.size), width_px, height_px, fps)


def _animation_figure(
    traj: np.ndarray,
    radius: float,
    bad: tuple[int, ...],
    with_contacts: bool,
    title: str,
    dpi: int,
) -> tuple[Figure, list[_BodyPanel], Any]:
    """The two panels (from above, from the side) with fixed axes, the static parts
    drawn once into the background, and the clock text."""
    segments = traj.shape[1]
    colors = [DAMAGED_COLOR if s in bad else SEGMENT_COLOR for s in range(segments)]
    edges = [HEAD_EDGE if s == 0 else c for s, c in enumerate(colors)]
    xy = traj[:, :, :2]
    axis, axis_label = _travel_axis(xy.mean(axis=1))
    side = np.stack([xy @ axis, traj[:, :, 2]], axis=-1)

    xlim, ylim = _limits(xy[:, :, 0], radius), _limits(xy[:, :, 1], radius)
    ulim = _limits(side[:, :, 0], radius)
    zlim = (min(0.0, float(traj[:, :, 2].min()) - radius), _limits(traj[:, :, 2], radius)[1])
    top_in, (xlim, ylim) = _fit_panel(xlim, ylim, (2.4, 5.5), centre_y=True)
    side_in, (ulim, zlim) = _fit_panel(ulim, zlim, (0.9, 2.0), centre_y=False)
    width_px = _even_pixels(_FIGURE_WIDTH_IN, dpi)
    height_px = _even_pixels(top_in + side_in + 1.9 + (0.3 if title else 0.0), dpi)

    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    top, low = fig.subplots(2, 1, height_ratios=[top_in, side_in])
    for ax, lims, labels in (
        (top, (xlim, ylim), ("x (m)", "y (m)")),
        (low, (ulim, zlim), (axis_label, "z (m)")),
    ):
        ax.set_xlim(*lims[0])
        ax.set_ylim(*lims[1])
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(labels[0], fontsize="small")
        ax.set_ylabel(labels[1], fontsize="small")
        ax.tick_params(labelsize="x-small")
        ax.grid(True, alpha=0.25)
    top.set_title("from above", fontsize="small", loc="left")
    low.set_title("from the side", fontsize="small", loc="left")
    ground = low.axhline(0.0, color="0.4", lw=1.0, zorder=1)
    legend = fig.legend(
        handles=_legend_handles(bad, with_contacts),
        loc="outside lower center",
        ncol=5,
        fontsize="x-small",
        frameon=False,
    )
    heading = fig.suptitle(title, fontsize="medium") if title else None
    _freeze_background(fig, [top, low], [ground, legend, heading])

    panels = [
        _BodyPanel(top, xy, radius, colors, edges),
        _BodyPanel(low, side, radius, colors, edges),
    ]
    clock = top.text(
        0.01,
        0.98,
        "",
        transform=top.transAxes,
        va="top",
        fontsize="small",
        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8},
    )
    return fig, panels, clock


def _write_frames(
    fig: Figure,
    writer: AbstractMovieWriter,
    rc: dict[str, str],
    path: Path,
    suffix: str,
    dpi: int,
    steps: list[int],
    show: Callable[[int], None],
) -> None:
    """Grab one frame per step into a temporary file beside ``path``, then rename it:
    the animation appears complete or not at all."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(
            dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{suffix}"
        )
    except OSError as exc:
        raise MediaError(f"cannot write {path}: {exc.strerror}") from None
    os.close(fd)
    try:
        with matplotlib.rc_context(rc):  # type: ignore[arg-type]  # keys typed as Literal
            try:
                with writer.saving(fig, tmp_name, dpi):
                    for step in steps:
                        show(step)
                        writer.grab_frame()
            except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
                if suffix == ".mp4":  # ffmpeg missing its encoder, or crashing
                    raise MediaError(f"ffmpeg could not write {path}: {exc}") from None
                raise
        os.chmod(tmp_name, 0o644)  # mkstemp makes it private; an animation is not
        os.replace(tmp_name, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise
