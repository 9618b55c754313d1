"""The paper's figures, from plain data: Fig. 2a/b/c, Fig. 3a/b and Fig. 8.

Every ``plot_*`` function draws on its own :class:`matplotlib.figure.Figure` (Agg
canvas, no pyplot state) and returns it: a notebook shows it, a caller saves it.
The functions of the same figures by their report names (``convergence_figure``,
...) write ``<stem>.png`` and ``<stem>.svg`` atomically and return the two paths
(:func:`snakebot.analysis._save.save_figure`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.ticker import MaxNLocator
from numpy.typing import ArrayLike

from snakebot.analysis._save import DPI, new_figure, save_figure
from snakebot.analysis.central_loop import central_loop
from snakebot.analysis.stats import carry_forward, curve_band
from snakebot.analysis.tracks import contact_tracks, mean_track_angle
from snakebot.physics import STATIONARY_DISPLACEMENT_M

#: Colours of the two grammars in every figure.
ARM_COLORS = {"G": "#1f77b4", "G*": "#d62728", "G*+": "#2ca02c"}
#: G*+ starts as G* (the same generation 0): dashed, so that it never hides G*'s curve.
ARM_LINESTYLES = {"G*+": "--"}
_OTHER_COLORS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22")
DAMAGED_EDGE = "#d62728"


def _arm_color(arm: str, index: int) -> str:
    return ARM_COLORS.get(arm, _OTHER_COLORS[index % len(_OTHER_COLORS)])


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _positions(trajectory: np.ndarray) -> np.ndarray:
    traj = np.asarray(trajectory, dtype=np.float64)
    if traj.ndim != 3 or traj.shape[2] < 2 or traj.shape[0] < 1 or traj.shape[1] < 1:
        raise ValueError(f"trajectory must have shape (steps, segments, 2 or 3), got {traj.shape}")
    if not np.isfinite(traj[:, :, :2]).all():
        raise ValueError("trajectory has non-finite positions")
    return traj


def _marker(label: str, **style: Any) -> Line2D:
    """A legend entry for a marker with no line (default: a circle of 8 points)."""
    return Line2D([], [], **{"ls": "", "marker": "o", "ms": 8, **style}, label=label)


#: Inches of a top-view figure outside its axes: across (tick labels, y label, pad)
#: and down (title, tick labels, x label); a legend below adds its own height.
_MARGIN_W, _MARGIN_H = 0.9, 0.95


def _legend_below(
    fig: Figure,
    handles: Sequence[Any],
    labels: Sequence[str] | None = None,
    max_columns: int | None = None,
    **style: Any,
) -> Legend:
    """A figure legend below the axes (off the data), the figure grown to hold it.

    As many columns as fit the figure's width (at most ``max_columns``); the
    figure gets taller by the legend's height, so the axes keep their size.
    """
    names = list(labels) if labels is not None else [h.get_label() for h in handles]
    room = fig.get_size_inches()[0] * DPI - 12  # pixels, less a small margin
    columns = min(len(names), max_columns or len(names))
    while True:
        legend = fig.legend(list(handles), names, loc="outside lower center", ncol=columns, **style)
        box = legend.get_window_extent()  # with the figure's own renderer
        if box.width <= room or columns == 1:
            break
        legend.remove()
        columns -= 1
    width, height = fig.get_size_inches()
    fig.set_size_inches(width, round((height + box.height / DPI + 0.05) * DPI) / DPI)
    return legend


def _frame(ax: Axes, xlim: tuple[float, float], ylim: tuple[float, float]) -> None:
    """Equal aspect over at least ``xlim`` by ``ylim``, widened to fill the axes box."""
    # limits through the data limits, not set_xlim: fixed limits would defeat "datalim"
    ax.update_datalim([(xlim[0], ylim[0]), (xlim[1], ylim[1])])
    ax.margins(0.0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()


def _frame_limits(
    xy: np.ndarray, radius: float, width: float = 6.0
) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """Axis limits around all points and a figure size (inches) that fits them.

    The limits pad the points by the radius plus 5% of the span. The axes get the
    data's aspect within 1.5..8.5 inches of height (a tall trial gets a narrower
    figure, down to 4.5 inches for the legend); with ``adjustable="datalim"`` any
    mismatch left widens the limits instead of leaving blank margins.
    """
    lo = xy.min(axis=0) - radius
    hi = xy.max(axis=0) + radius
    span = hi - lo
    pad = max(radius, 0.05 * float(span.max()))
    lo, hi = lo - pad, hi + pad
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    inner = width - _MARGIN_W
    if inner * aspect > 8.5:
        inner = max(8.5 / aspect, 4.5 - _MARGIN_W)
    axes_height = min(max(inner * aspect, 1.5), 8.5)
    size = (
        round((inner + _MARGIN_W) * DPI) / DPI,  # whole pixels in the PNG
        round((axes_height + _MARGIN_H) * DPI) / DPI,
    )
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])), size


# --------------------------------------------------------------------------- Fig. 2a

#: Past this many runs, Fig. 2a's legend has one entry for all runs instead of one each.
_MAX_RUN_ENTRIES = 12
FITNESS_LABEL = "Best fitness (100 = travelled 2 body lengths)"


def _runs_with_summary(ax: Axes, rows: Mapping[str, np.ndarray]) -> list[Artist]:
    """Fig. 2a's thin run lines under their median and interquartile band; legend handles."""
    runs: list[Artist] = []
    for i, (label, y) in enumerate(rows.items()):
        x = np.arange(y.size)
        color = f"C{i % 10}"
        style = "-" if i < 10 else "--"  # past ten runs the colours repeat
        (line,) = ax.step(x, y, where="post", ls=style, color=color, lw=0.9, alpha=0.55)
        ax.plot(x[-1:], y[-1:], "o", color=color, ms=3, alpha=0.7)
        line.set_label(label)
        runs.append(line)
    stacked = carry_forward(list(rows.values()))
    gens = np.arange(stacked.shape[1])
    low, median, high = np.percentile(stacked, [25.0, 50.0, 75.0], axis=0)
    band = ax.fill_between(
        gens,
        low,
        high,
        step="post",
        color="0.35",
        alpha=0.22,
        lw=0,
        zorder=3,
        label="interquartile range",
    )
    (mid,) = ax.step(
        gens,
        median,
        where="post",
        color="black",
        lw=2.2,
        zorder=4,
        label=f"median of {len(rows)} runs",
    )
    if len(runs) > _MAX_RUN_ENTRIES:
        runs = [Line2D([], [], color="C0", lw=0.9, alpha=0.55, label="each run")]
    return [mid, band, *runs]


def plot_convergence(
    curves: Mapping[str, Sequence[float]],
    title: str = "Best fitness over generations",
    target: float | None = 100.0,
) -> Figure:
    """Fig. 2a: the best fitness of every run over the generations, and their median.

    ``curves`` maps a run label (e.g. ``"run 3"``) to its best fitness per generation,
    generation 0 (the initial population) first; runs may have different lengths
    (a run that reached the target stops early). Each run is drawn as a thin, light
    step line (the best so far holds until a generation improves on it; ``where="post"``)
    ending in a dot at its last generation. Over them: the median across runs per
    generation and the interquartile band (25th to 75th percentile), computed with the
    runs that stopped early carried forward at their last value
    (:func:`snakebot.analysis.stats.carry_forward`). ``target`` draws a dashed
    horizontal line (the termination fitness, 100 in the paper); ``None`` omits it.
    The legend sits to the right of the axes, off the data.
    """
    if not curves:
        raise ValueError("convergence_figure needs at least one run")
    rows = {}
    for label, curve in curves.items():
        y = np.asarray(curve, dtype=np.float64).ravel()
        if y.size == 0:
            raise ValueError(f"run {label!r} has no generations")
        rows[str(label)] = y
    fig = new_figure(7.6, 4.2)
    ax = fig.add_subplot()
    handles: list[Artist] = []
    if len(rows) == 1:  # the run is its own median: one bold line
        ((label, y),) = rows.items()
        (line,) = ax.step(np.arange(y.size), y, where="post", color="black", lw=1.8, label=label)
        ax.plot([y.size - 1], y[-1:], "o", color="black", ms=4)
        handles.append(line)
    else:
        handles += _runs_with_summary(ax, rows)
    if target is not None:
        handles.insert(
            2 if len(rows) > 1 else 1,
            ax.axhline(target, color="#d62728", ls="--", lw=1.1, label=f"target ({target:g})"),
        )
    longest = max(y.size for y in rows.values())
    ax.set_xlabel("Generation")
    ax.set_ylabel(FITNESS_LABEL)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlim(-0.3, max(longest - 1, 1) + 0.3)  # room for the end dots
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    fig.legend(handles=handles, loc="outside right upper", fontsize="small")
    return fig


# --------------------------------------------------------------------------- Fig. 2b/c


def plot_gait_top_view(
    trajectory: np.ndarray,
    radius: float,
    every: int = 10,
    damaged: Sequence[int] = (),
    title: str = "",
    *,
    dt: float | None = None,
) -> Figure:
    """Fig. 2b/c: the body seen from above, every ``every`` control steps.

    ``trajectory`` is ``(steps, segments, 3)`` (or 2) metres, step 0 the start. The
    segments of each snapshot (steps 0, every, 2*every, ... and always the last) are
    drawn as circles of ``radius``, light grey for early snapshots to dark grey for
    late ones; the segments listed in ``damaged`` (indices, as in
    :func:`snakebot.physics.record`) get a red edge. The centre of mass (mean of the
    segment centres: the segments have equal mass) at the same steps is drawn as a
    trail of black dots. Axes in metres, equal aspect; the legend sits below the
    axes, off the data. With ``dt`` (seconds per control step) the legend also gives
    the snapshot times in seconds.
    """
    traj = _positions(trajectory)
    if not radius > 0:
        raise ValueError(f"radius must be > 0, got {radius}")
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    if dt is not None and not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    steps, segments = traj.shape[:2]
    bad = sorted({int(s) for s in damaged})
    for s in bad:
        if not 0 <= s < segments:
            raise ValueError(f"damaged segment {s} out of range 0..{segments - 1}")
    frames = list(range(0, steps, every))
    if frames[-1] != steps - 1:
        frames.append(steps - 1)
    xy = traj[:, :, :2]
    com = xy.mean(axis=1)
    xlim, ylim, size = _frame_limits(xy[frames].reshape(-1, 2), radius)
    fig = new_figure(*size)
    ax = fig.add_subplot()

    shades = np.linspace(0.85, 0.25, len(frames)) if len(frames) > 1 else np.array([0.25])
    damaged_mask = np.zeros(segments, dtype=bool)
    damaged_mask[bad] = True
    for k, (t, shade) in enumerate(zip(frames, shades, strict=True)):
        face = (shade, shade, shade)
        edge = tuple(max(0.0, c - 0.2) for c in face)
        circles = [Circle((float(x), float(y)), radius) for x, y in xy[t]]
        edges = [DAMAGED_EDGE if damaged_mask[s] else edge for s in range(segments)]
        widths = [1.6 if damaged_mask[s] else 0.5 for s in range(segments)]
        ax.add_collection(
            PatchCollection(
                circles, facecolors=[face], edgecolors=edges, linewidths=widths, zorder=2 + k
            )
        )
    ax.plot(com[frames, 0], com[frames, 1], "o", color="black", ms=3.5, zorder=3 + len(frames))

    _frame(ax, xlim, ylim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.25, zorder=0)
    if title:
        ax.set_title(title)

    def when(step: int) -> str:
        return f"step {step}" if dt is None else f"step {step} ({step * dt:.4g} s)"

    interval = f"every {every} steps" if dt is None else f"every {every} steps ({every * dt:.4g} s)"
    handles = [
        _marker(f"body at {when(frames[0])}", mfc=(0.85,) * 3, mec=(0.65,) * 3),
        _marker(f"body at {when(frames[-1])}", mfc=(0.25,) * 3, mec=(0.05,) * 3),
        _marker(f"centre of mass, {interval}", ms=3.5, color="black"),
    ]
    if bad:
        handles.append(_marker("damaged segment", mfc="white", mec=DAMAGED_EDGE, mew=1.6))
    _legend_below(fig, handles, fontsize="x-small", max_columns=2)
    return fig


# --------------------------------------------------------------------------- Fig. 3a


def plot_central_segment(
    trajectory: np.ndarray,
    *,
    dt: float,
    segment: int | None = None,
    title: str = "",
) -> Figure:
    """Fig. 3a: the path of the central segment (cs) around the centre of mass (cm).

    The path relative to the centre of mass (see
    :func:`snakebot.analysis.central_loop.central_loop`) in a frame that moves with
    the body and points along the whole trial's heading: left, seen from the side
    (along the heading, height); right, seen from above (along the heading,
    across it). Colour is time (s); the loop's size and number of turns head the
    legend below the panels. Axes in metres, equal aspect, the same scale in both
    panels.
    """
    traj = _positions(trajectory)
    if traj.shape[2] != 3:
        raise ValueError(f"trajectory must have shape (steps, segments, 3), got {traj.shape}")
    loop = central_loop(traj, dt, segment)
    com = traj[:, :, :2].mean(axis=1)
    move = com[-1] - com[0]
    length = float(np.hypot(*move))
    if length >= STATIONARY_DISPLACEMENT_M:  # a heading; below it Fig. 3a uses x, y
        along = move / length
        names = ("along the heading (m)", "across the heading (m)")
    else:
        along = np.array([1.0, 0.0])
        names = ("x (m)", "y (m)")
    across = np.array([-along[1], along[0]])
    rel = loop.relative
    views = {
        "seen from the side": (rel[:, :2] @ along, rel[:, 2], names[0], "height (m)"),
        "seen from above": (rel[:, :2] @ along, rel[:, :2] @ across, names[0], names[1]),
    }
    reach = max(float(np.abs(rel).max()) * 1.15, 0.01)
    times = np.arange(rel.shape[0]) * dt
    fig = new_figure(8.4, 4.0)
    axes = fig.subplots(1, 2)
    lines = None
    for ax, (view, (h, v, hname, vname)) in zip(axes, views.items(), strict=True):
        points = np.stack([h, v], axis=1)
        lines = LineCollection(
            list(np.stack([points[:-1], points[1:]], axis=1)), cmap="viridis", linewidths=1.2
        )
        lines.set_array(times[:-1] if times.size > 1 else times)
        ax.add_collection(lines)
        ax.plot(
            h[:1],
            v[:1],
            "o",
            mfc="white",
            mec="black",
            ms=5,
            label="central segment (cs) at the start",
        )
        ax.plot([0.0], [0.0], "+", color="black", ms=10, mew=1.6, label="centre of mass (cm)")
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(hname)
        ax.set_ylabel(vname)
        ax.set_title(view, fontsize="medium")
        ax.grid(True, alpha=0.25)
    if lines is not None:
        fig.colorbar(lines, ax=list(axes), label="time (s)", shrink=0.8)
    if loop.turns > 0:
        summary = f"segment {loop.segment}: loop radius {loop.radius_m:.3f} m, "
        summary += f"{loop.turns:.1f} turns"
    else:
        summary = f"segment {loop.segment}: no loop (radius {loop.radius_m:.1g} m)"
    if title:
        fig.suptitle(title)
    handles, _labels = axes[0].get_legend_handles_labels()
    _legend_below(fig, handles, fontsize="x-small", title=summary, title_fontsize="small")
    return fig


# --------------------------------------------------------------------------- Fig. 3b

#: Colour of the fitted track lines (and their imprints) in Fig. 3b.
TRACK_COLOR = "#1f77b4"
_CONTACT_GREY = "0.72"


def plot_contact_traces(
    trajectory: np.ndarray,
    ground_contacts: np.ndarray,
    radius: float,
    title: str = "",
    min_footprints: int = 3,
) -> Figure:
    """Fig. 3b: where the body touched the ground, and the straight tracks found in it.

    Light grey dots: the centre of every segment at every step it touches the ground.
    Blue: the tracks of :func:`snakebot.analysis.tracks.contact_tracks`, each as its
    fitted straight line (over the imprints it was fitted to, small dots). Black
    line: the path of the centre of mass, from the open circle. The legend, below
    the axes, gives the number of tracks and their footprint-weighted mean angle to
    the direction of travel (:func:`snakebot.analysis.tracks.mean_track_angle`).
    Axes in metres, equal aspect.
    """
    traj = _positions(trajectory)
    contacts = np.asarray(ground_contacts, dtype=bool)
    if contacts.shape != traj.shape[:2]:
        raise ValueError(f"ground_contacts must have shape {traj.shape[:2]}, got {contacts.shape}")
    if not radius > 0:
        raise ValueError(f"radius must be > 0, got {radius}")
    xy = traj[:, :, :2]
    com = xy.mean(axis=1)
    points = xy[contacts]
    tracks = contact_tracks(traj, contacts, min_footprints)
    xlim, ylim, size = _frame_limits(xy.reshape(-1, 2), radius)
    fig = new_figure(*size)
    ax = fig.add_subplot()
    handles: list[Artist] = []
    (dots,) = ax.plot(
        points[:, 0],
        points[:, 1],
        ".",
        color=_CONTACT_GREY,
        ms=2.5,
        zorder=1,
        label="segment on the ground",
    )
    handles.append(dots)
    for track in tracks:
        ax.plot(*track.footprints.T, ".", color=TRACK_COLOR, ms=3.0, alpha=0.6, zorder=2)
        (line,) = ax.plot(
            *track.line().T, "-", color=TRACK_COLOR, lw=2.4, solid_capstyle="butt", zorder=3
        )
    if tracks:
        line.set_label("track (fitted line over its imprints)")
        handles.append(line)
    (path,) = ax.plot(com[:, 0], com[:, 1], "-", color="black", lw=1.1, zorder=4)
    ax.plot(com[:1, 0], com[:1, 1], "o", mfc="white", mec="black", ms=5, zorder=5)
    path.set_label("centre of mass (from the circle)")
    handles.append(path)
    angle = mean_track_angle(tracks)
    if not tracks:
        summary = "no tracks"
    elif math.isnan(angle):
        summary = f"{_count(len(tracks), 'track')}, no direction of travel"
    else:
        summary = f"{_count(len(tracks), 'track')} at {angle:.0f}° to the direction of travel"
    _frame(ax, xlim, ylim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.25)
    if title:
        ax.set_title(title)
    _legend_below(fig, handles, fontsize="x-small", title=summary, title_fontsize="small")
    return fig


# --------------------------------------------------------------------------- Fig. 8


#: Fewest runs of an arm for which Fig. 8 draws a confidence band (fewer: the runs).
MIN_BAND_RUNS = 5


@dataclass(frozen=True)
class Panel:
    """One damage level of Fig. 8.

    ``arms`` maps a grammar name (``"G"``, ``"G*"``) to a ``(runs, generations)``
    array of Fd/Fh (best fitness of the damaged population over the best fitness of
    the healthy best-of-run programs), one row per independent run, column ``g``
    for ``generations[g]``. NaN marks a missing value (it is left out of that
    generation's mean); for runs that stopped early prefer
    :func:`snakebot.analysis.stats.carry_forward`, since the best fitness stays.
    """

    label: str  # e.g. "1 segment"
    generations: ArrayLike  # stored as a 1-d numpy array
    arms: Mapping[str, ArrayLike]  # stored as a dict of 2-d float arrays

    def __post_init__(self) -> None:
        gens = np.asarray(self.generations).ravel()
        if gens.size == 0:
            raise ValueError(f"panel {self.label!r}: no generations")
        if not self.arms:
            raise ValueError(f"panel {self.label!r}: no arms")
        arms = {}
        for name, runs in self.arms.items():
            arr = np.asarray(runs, dtype=np.float64)
            if arr.ndim == 1:
                arr = arr[None, :]
            if arr.ndim != 2 or arr.shape[1] != gens.size or arr.shape[0] == 0:
                raise ValueError(
                    f"panel {self.label!r}, arm {name!r}: expected (runs, {gens.size}) values, "
                    f"got shape {np.shape(runs)}"
                )
            arms[str(name)] = arr
        object.__setattr__(self, "generations", gens)
        object.__setattr__(self, "arms", arms)


def plot_adaptation(
    panels: Sequence[Panel],
    level: float = 0.95,
    method: Literal["t", "bootstrap"] = "t",
    rng: np.random.Generator | None = None,
    reference: float | None = 1.0,
) -> Figure:
    """Fig. 8: mean Fd/Fh over generations per grammar, one panel per damage level.

    Panels sit side by side with a shared y axis, labelled (a), (b), ... in order.
    Each arm is drawn as its mean over runs with a ``level`` confidence band on the
    mean: a Student-t interval (``method="t"``) or a percentile bootstrap
    (``method="bootstrap"``, drawn with ``rng``; default ``default_rng(0)``, so the
    figure is reproducible). An arm with fewer than :data:`MIN_BAND_RUNS` runs in a
    panel has no band there but its runs drawn thin (a t interval at n = 2 is 13
    standard errors wide: honest, but it says nothing a reader can use, and it
    hides the other arm). A dotted
    line marks ``reference`` (1.0: the healthy velocity). One legend for all
    panels sits below them, off the data; it gives each arm's number of runs (a
    range when the panels differ).
    """
    if not panels:
        raise ValueError("adaptation_figure needs at least one panel")
    gen = rng if rng is not None else np.random.default_rng(0)
    n = len(panels)
    fig = new_figure(0.6 + 3.0 * n, 3.4)
    axes = fig.subplots(1, n, sharey=True, squeeze=False)[0]
    entries: dict[str, tuple[Patch, Line2D]] = {}
    counts: dict[str, list[int]] = {}
    for k, (ax, panel) in enumerate(zip(axes, panels, strict=True)):
        for i, (arm, arm_runs) in enumerate(panel.arms.items()):
            runs = np.asarray(arm_runs, dtype=np.float64)
            color = _arm_color(arm, i)
            mean, low, high = curve_band(runs, level, method, gen)
            gens = np.asarray(panel.generations)
            if runs.shape[0] >= MIN_BAND_RUNS:
                ax.fill_between(gens, low, high, color=color, alpha=0.2, lw=0)
            else:  # too few runs for a useful interval: show the runs themselves
                for row in runs:
                    ax.plot(gens, row, color=color, lw=0.7, alpha=0.5)
            (line,) = ax.plot(gens, mean, color=color, lw=1.6, ls=ARM_LINESTYLES.get(arm, "-"))
            entries.setdefault(arm, (Patch(color=color, alpha=0.2), line))
            counts.setdefault(arm, []).append(runs.shape[0])
        if reference is not None:
            ax.axhline(reference, color="black", ls=":", lw=1.0)
        ax.set_title(
            f"({chr(ord('a') + k)}) {panel.label}" if n > 1 else panel.label, fontsize="medium"
        )
        ax.set_xlabel("Generation")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("$F_d / F_h$ (damaged / healthy best fitness)")
    handles: list[Any] = []
    labels = []
    for arm, handle in entries.items():
        low_n, high_n = min(counts[arm]), max(counts[arm])
        runs_text = f"n={low_n}" if low_n == high_n else f"n={low_n}-{high_n}"
        handles.append(handle)
        if low_n >= MIN_BAND_RUNS:
            labels.append(f"{arm}: mean, {level:.0%} CI ({runs_text})")
        elif high_n < MIN_BAND_RUNS:
            labels.append(f"{arm}: mean and each run ({runs_text}: too few for a CI)")
        else:
            labels.append(
                f"{arm}: mean, {level:.0%} CI; each run where n<{MIN_BAND_RUNS} ({runs_text})"
            )
    if reference is not None:
        handles.append(Line2D([], [], color="black", ls=":", lw=1.0))
        labels.append(f"healthy ({reference:g})")
    _legend_below(fig, handles, labels, fontsize="small")
    return fig


def panel_from_runs(label: str, arms: Mapping[str, Sequence[ArrayLike]]) -> Panel:
    """A :class:`Panel` from each arm's per-run curves (lists of unequal length allowed).

    Runs are stacked with :func:`snakebot.analysis.stats.carry_forward` to the
    longest run of the panel; generations are numbered from 0.
    """
    longest = max((np.size(c) for curves in arms.values() for c in curves), default=0)
    if longest == 0:
        raise ValueError(f"panel {label!r}: no values")
    stacked = {a: carry_forward(c, longest) for a, c in arms.items()}
    return Panel(label, np.arange(longest), stacked)


# --------------------------------------------------------------------------- files


def convergence_figure(
    curves: Mapping[str, Sequence[float]],
    path_stem: Path | str,
    title: str = "Best fitness over generations",
    target: float | None = 100.0,
) -> list[Path]:
    """:func:`plot_convergence`, written as ``<path_stem>.png`` and ``.svg``; the paths."""
    return save_figure(plot_convergence(curves, title=title, target=target), path_stem)


def gait_top_view(
    trajectory: np.ndarray,
    radius: float,
    path_stem: Path | str,
    every: int = 10,
    damaged: Sequence[int] = (),
    title: str = "",
    *,
    dt: float | None = None,
) -> list[Path]:
    """:func:`plot_gait_top_view`, written as ``<path_stem>.png`` and ``.svg``; the paths."""
    return save_figure(
        plot_gait_top_view(trajectory, radius, every=every, damaged=damaged, title=title, dt=dt),
        path_stem,
    )


def central_segment_figure(
    trajectory: np.ndarray,
    path_stem: Path | str,
    *,
    dt: float,
    segment: int | None = None,
    title: str = "",
) -> list[Path]:
    """:func:`plot_central_segment`, written as ``<path_stem>.png`` and ``.svg``; the paths."""
    return save_figure(
        plot_central_segment(trajectory, dt=dt, segment=segment, title=title), path_stem
    )


def contact_traces_figure(
    trajectory: np.ndarray,
    ground_contacts: np.ndarray,
    radius: float,
    path_stem: Path | str,
    title: str = "",
    min_footprints: int = 3,
) -> list[Path]:
    """:func:`plot_contact_traces`, written as ``<path_stem>.png`` and ``.svg``; the paths."""
    return save_figure(
        plot_contact_traces(
            trajectory, ground_contacts, radius, title=title, min_footprints=min_footprints
        ),
        path_stem,
    )


def adaptation_figure(
    panels: Sequence[Panel],
    path_stem: Path | str,
    level: float = 0.95,
    method: Literal["t", "bootstrap"] = "t",
    rng: np.random.Generator | None = None,
    reference: float | None = 1.0,
) -> list[Path]:
    """:func:`plot_adaptation`, written as ``<path_stem>.png`` and ``.svg``; the paths."""
    return save_figure(
        plot_adaptation(panels, level=level, method=method, rng=rng, reference=reference), path_stem
    )
