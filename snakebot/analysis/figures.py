"""The paper's figures, from plain data: Fig. 2a/b/c, Fig. 3a/b and Fig. 8.

Every function draws on its own :class:`matplotlib.figure.Figure` (Agg canvas, no
pyplot state), writes ``<stem>.png`` and ``<stem>.svg`` atomically and returns the
two paths (see :func:`snakebot.analysis._save.save_figure`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.ticker import MaxNLocator
from numpy.typing import ArrayLike

from snakebot.analysis._save import new_figure, save_figure
from snakebot.analysis.central_loop import central_loop
from snakebot.analysis.stats import carry_forward, curve_band
from snakebot.analysis.tracks import contact_tracks

#: Colours of the two grammars in every figure.
ARM_COLORS = {"G": "#1f77b4", "G*": "#d62728"}
_OTHER_COLORS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22")
DAMAGED_EDGE = "#d62728"


def _arm_color(arm: str, index: int) -> str:
    return ARM_COLORS.get(arm, _OTHER_COLORS[index % len(_OTHER_COLORS)])


def _positions(trajectory: np.ndarray) -> np.ndarray:
    traj = np.asarray(trajectory, dtype=np.float64)
    if traj.ndim != 3 or traj.shape[2] < 2 or traj.shape[0] < 1 or traj.shape[1] < 1:
        raise ValueError(f"trajectory must have shape (steps, segments, 2 or 3), got {traj.shape}")
    if not np.isfinite(traj[:, :, :2]).all():
        raise ValueError("trajectory has non-finite positions")
    return traj


def _frame_limits(
    xy: np.ndarray, radius: float, width: float = 6.0
) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """Axis limits around all points (padded by the radius plus 5% of the span) and a
    figure size (inches) with roughly the aspect of the data."""
    lo = xy.min(axis=0) - radius
    hi = xy.max(axis=0) + radius
    span = hi - lo
    pad = max(radius, 0.05 * float(span.max()))
    lo, hi = lo - pad, hi + pad
    span = hi - lo
    height = min(max(width * float(span[1] / span[0]), 2.5), 9.0) + 0.6  # + room for labels
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])), (width, height)


# --------------------------------------------------------------------------- Fig. 2a


def convergence_figure(
    curves: Mapping[str, Sequence[float]],
    path_stem: Path | str,
    title: str = "Best fitness over generations",
    target: float | None = 100.0,
) -> list[Path]:
    """Fig. 2a: the best fitness of every run over the generations, one labelled line each.

    ``curves`` maps a run label (e.g. ``"run 3"``) to its best fitness per generation,
    generation 0 (the initial population) first; runs may have different lengths
    (a run that reached the target stops early). ``target`` draws a dashed
    horizontal line (the termination fitness, 100 in the paper); ``None`` omits it.
    """
    if not curves:
        raise ValueError("convergence_figure needs at least one run")
    fig = new_figure(6.4, 4.2)
    ax = fig.add_subplot()
    palette = [f"C{i}" for i in range(10)]
    for i, (label, curve) in enumerate(curves.items()):
        y = np.asarray(curve, dtype=np.float64).ravel()
        if y.size == 0:
            raise ValueError(f"run {label!r} has no generations")
        x = np.arange(y.size)
        style = "-" if i < 10 else "--"  # past ten runs the colours repeat
        ax.plot(x, y, style, color=palette[i % 10], lw=1.4, marker="o", ms=2.5, label=str(label))
    if target is not None:
        ax.axhline(target, color="black", ls="--", lw=1.0, label=f"target ({target:g})")
    ax.set_xlabel("Generation")
    ax.set_ylabel("Best fitness")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlim(left=0)
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    ax.legend(fontsize="small", ncol=2 if len(curves) > 5 else 1, loc="best")
    return save_figure(fig, path_stem)


# --------------------------------------------------------------------------- Fig. 2b/c


def gait_top_view(
    trajectory: np.ndarray,
    radius: float,
    path_stem: Path | str,
    every: int = 10,
    damaged: Sequence[int] = (),
    title: str = "",
) -> list[Path]:
    """Fig. 2b/c: the body seen from above, every ``every`` control steps.

    ``trajectory`` is ``(steps, segments, 3)`` (or 2) metres, step 0 the start. The
    segments of each snapshot (steps 0, every, 2*every, ... and always the last) are
    drawn as circles of ``radius``, light grey for early snapshots to dark grey for
    late ones; the segments listed in ``damaged`` (indices, as in
    :func:`snakebot.physics.record`) get a red edge. The centre of mass (mean of the
    segment centres: the segments have equal mass) at the same steps is drawn as a
    trail of black dots. Axes in metres, equal aspect.
    """
    traj = _positions(trajectory)
    if not radius > 0:
        raise ValueError(f"radius must be > 0, got {radius}")
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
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

    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.25, zorder=0)
    if title:
        ax.set_title(title)
    handles = [
        Line2D(
            [],
            [],
            ls="",
            marker="o",
            ms=8,
            mfc=(0.85,) * 3,
            mec=(0.65,) * 3,
            label=f"segments, step {frames[0]}",
        ),
        Line2D(
            [],
            [],
            ls="",
            marker="o",
            ms=8,
            mfc=(0.25,) * 3,
            mec=(0.05,) * 3,
            label=f"segments, step {frames[-1]}",
        ),
        Line2D(
            [],
            [],
            ls="",
            marker="o",
            ms=3.5,
            color="black",
            label=f"centre of mass, every {every} steps",
        ),
    ]
    if bad:
        handles.append(
            Line2D(
                [],
                [],
                ls="",
                marker="o",
                ms=8,
                mfc="white",
                mec=DAMAGED_EDGE,
                mew=1.6,
                label="damaged segment",
            )
        )
    ax.legend(handles=handles, fontsize="x-small", loc="best", framealpha=0.8)
    return save_figure(fig, path_stem)


# --------------------------------------------------------------------------- Fig. 3a

#: Below this centre-of-mass displacement the trial has no heading; Fig. 3a then uses x, y.
_MIN_HEADING_M = 0.015


def central_segment_figure(
    trajectory: np.ndarray,
    path_stem: Path | str,
    *,
    dt: float,
    segment: int | None = None,
    title: str = "",
) -> list[Path]:
    """Fig. 3a: the path of the central segment (cs) around the centre of mass (cm).

    The path relative to the centre of mass (see
    :func:`snakebot.analysis.central_loop.central_loop`) in a frame that moves with
    the body and points along the whole trial's heading: left, seen from the side
    (along the heading, height); right, seen from above (along the heading,
    across it). Colour is time; the loop's size and number of turns are written in
    the corner. Axes in metres, equal aspect, the same scale in both panels.
    """
    traj = _positions(trajectory)
    if traj.shape[2] != 3:
        raise ValueError(f"trajectory must have shape (steps, segments, 3), got {traj.shape}")
    loop = central_loop(traj, dt, segment)
    com = traj[:, :, :2].mean(axis=1)
    move = com[-1] - com[0]
    length = float(np.hypot(*move))
    if length >= _MIN_HEADING_M:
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
        ax.plot(h[:1], v[:1], "o", mfc="white", mec="black", ms=5, label="cs at the start")
        ax.plot([0.0], [0.0], "+", color="black", ms=10, mew=1.6, label="cm")
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(hname)
        ax.set_ylabel(vname)
        ax.set_title(view, fontsize="medium")
        ax.grid(True, alpha=0.25)
    if lines is not None:
        fig.colorbar(lines, ax=list(axes), label="time (s)", shrink=0.8)
    axes[0].legend(fontsize="x-small", loc="upper left", framealpha=0.8)
    if loop.turns > 0:
        summary = f"segment {loop.segment}: loop radius {loop.radius_m:.3f} m, "
        summary += f"{loop.turns:.1f} turns"
    else:
        summary = f"segment {loop.segment}: no loop (radius {loop.radius_m:.1g} m)"
    axes[1].text(0.02, 0.02, summary, transform=axes[1].transAxes, fontsize="x-small")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path_stem)


# --------------------------------------------------------------------------- Fig. 3b


def contact_traces_figure(
    trajectory: np.ndarray,
    ground_contacts: np.ndarray,
    radius: float,
    path_stem: Path | str,
    title: str = "",
    min_footprints: int = 3,
) -> list[Path]:
    """Fig. 3b: where the body touched the ground, and the tracks found in it.

    Grey dots: the centre of every segment at every step it touches the ground.
    Coloured lines: the footprints of each track of
    :func:`snakebot.analysis.tracks.contact_tracks`, in the order they were laid.
    Black line: the path of the centre of mass. The footprint-weighted angle between
    tracks and heading is written in the corner when there are tracks.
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
    if points.size:
        ax.plot(points[:, 0], points[:, 1], ".", color="0.6", ms=2.5, label="ground contact")
    for i, track in enumerate(tracks):
        ax.plot(
            track.footprints[:, 0],
            track.footprints[:, 1],
            "-o",
            color=f"C{i % 10}",
            lw=1.0,
            ms=2.0,
            label="tracks" if i == 0 else None,
        )
    ax.plot(com[:, 0], com[:, 1], "-", color="black", lw=1.2, label="centre of mass")
    angles = [t.angle_deg for t in tracks if not math.isnan(t.angle_deg)]
    if angles:
        weights = [len(t.segments) for t in tracks if not math.isnan(t.angle_deg)]
        mean = float(np.average(angles, weights=weights))
        ax.text(
            0.02,
            0.02,
            f"{len(tracks)} tracks, {mean:.0f}° to heading",
            transform=ax.transAxes,
            fontsize="small",
            va="bottom",
        )
    else:
        ax.text(0.02, 0.02, "no tracks", transform=ax.transAxes, fontsize="small")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.25)
    if title:
        ax.set_title(title)
    ax.legend(fontsize="x-small", loc="best", framealpha=0.8)
    return save_figure(fig, path_stem)


# --------------------------------------------------------------------------- Fig. 8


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


def adaptation_figure(
    panels: Sequence[Panel],
    path_stem: Path | str,
    level: float = 0.95,
    method: Literal["t", "bootstrap"] = "t",
    rng: np.random.Generator | None = None,
    reference: float | None = 1.0,
) -> list[Path]:
    """Fig. 8: mean Fd/Fh over generations per grammar, one panel per damage level.

    Panels sit side by side with a shared y axis, labelled (a), (b), ... in order.
    Each arm is drawn as its mean over runs with a ``level`` confidence band on the
    mean: a Student-t interval (``method="t"``) or a percentile bootstrap
    (``method="bootstrap"``, drawn with ``rng``; default ``default_rng(0)``, so the
    figure is reproducible). A generation with a single run has no band. A dotted
    line marks ``reference`` (1.0: the healthy velocity).
    """
    if not panels:
        raise ValueError("adaptation_figure needs at least one panel")
    gen = rng if rng is not None else np.random.default_rng(0)
    n = len(panels)
    fig = new_figure(0.6 + 3.0 * n, 3.4)
    axes = fig.subplots(1, n, sharey=True, squeeze=False)[0]
    for k, (ax, panel) in enumerate(zip(axes, panels, strict=True)):
        handles: list[tuple[Patch, Line2D]] = []
        labels: list[str] = []
        for i, (arm, arm_runs) in enumerate(panel.arms.items()):
            runs = np.asarray(arm_runs, dtype=np.float64)
            color = _arm_color(arm, i)
            mean, low, high = curve_band(runs, level, method, gen)
            gens = np.asarray(panel.generations)
            ax.fill_between(gens, low, high, color=color, alpha=0.2, lw=0)
            (line,) = ax.plot(gens, mean, color=color, lw=1.6)
            handles.append((Patch(color=color, alpha=0.2), line))
            labels.append(f"{arm} (n={runs.shape[0]})")
        if reference is not None:
            ax.axhline(reference, color="black", ls=":", lw=1.0)
        ax.set_title(
            f"({chr(ord('a') + k)}) {panel.label}" if n > 1 else panel.label, fontsize="medium"
        )
        ax.set_xlabel("Generation")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.set_ylabel("$F_d / F_h$")
            ax.legend(
                handles,
                labels,
                fontsize="small",
                loc="best",
                title=f"mean, {level:.0%} CI",
                title_fontsize="x-small",
            )
    return save_figure(fig, path_stem)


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
