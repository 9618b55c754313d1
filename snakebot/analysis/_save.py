"""Writing a finished figure as PNG and SVG, atomically and reproducibly."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # no display, whatever the caller's environment says

from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from snakebot.errors import OutputError  # noqa: E402

#: Every figure is written in these formats, in this order.
FORMATS = ("png", "svg")
#: Raster resolution of the PNG files.
DPI = 150

# Without these, two runs of the same figure give different files (dates, random ids).
_METADATA = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": None},
}
_RC: dict[str, Any] = {"svg.hashsalt": "snakegp", "svg.fonttype": "path"}


def new_figure(width: float, height: float) -> Figure:
    """A figure of the given size (inches) on an Agg canvas, outside pyplot's global state.

    Its resolution is :data:`DPI`, the one it is saved at, so the window extents of
    its artists (after ``fig.canvas.draw()``) are pixel positions in the PNG file
    (from the bottom left), and the PNG is ``width * DPI`` by ``height * DPI`` pixels.
    """
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def output_paths(path_stem: Path | str) -> list[Path]:
    """The files a figure with this stem is written to: ``stem.png`` and ``stem.svg``.

    A trailing ``.png`` or ``.svg`` on the stem is ignored; any other dot is part of
    the name (``fig2.a`` gives ``fig2.a.png``).
    """
    stem = Path(path_stem)
    if stem.suffix.lower() in {f".{fmt}" for fmt in FORMATS}:
        stem = stem.with_suffix("")
    if not stem.name:
        raise ValueError(f"figure path stem {str(path_stem)!r} has no file name")
    return [stem.parent / f"{stem.name}.{fmt}" for fmt in FORMATS]


def save_figure(fig: Figure, path_stem: Path | str) -> list[Path]:
    """Write ``fig`` as PNG and SVG next to each other; return the written paths.

    Each file is first written to a temporary file in the target directory and then
    moved into place with :func:`os.replace`, so a reader never sees half a file.
    The parent directory is created if needed.
    """
    paths = output_paths(path_stem)
    paths[0].parent.mkdir(parents=True, exist_ok=True)
    with matplotlib.rc_context(_RC):  # type: ignore[arg-type]  # keys typed as Literal
        for path, fmt in zip(paths, FORMATS, strict=True):
            fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
            try:
                with os.fdopen(fd, "wb") as handle:
                    fig.savefig(handle, format=fmt, dpi=DPI, metadata=_METADATA[fmt])
                os.chmod(tmp_name, 0o644)  # mkstemp makes it private; a figure is not
                os.replace(tmp_name, path)
            except BaseException as exc:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp_name)
                if isinstance(exc, OSError):
                    raise OutputError.of(exc, path) from None
                raise
    return paths
