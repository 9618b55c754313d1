"""One self-contained HTML page per experiment directory: DIR/report.html.

Everything a reader needs is inside the file, so it opens from disk with no
server and no network: figures (DIR/figures/**, PNG or else SVG) and animations
(DIR/animations/*.gif) as base64 data URIs, styles and a short script
inline, no fonts or scripts from elsewhere. The page holds the manifest's
essentials (seed, versions, git commit, physics), the tables (per run for an
evolve experiment; the recovery table and the per-level numbers beside the
paper's for an adapt experiment), the gait analysis when DIR/gait-analysis.json
exists, and every best-of-run program in its three forms (programs.md).

On load the script sets ``document.body.dataset.rendered = "ok"`` only if every
image decoded (naturalWidth > 0), and records the counts in ``data-images`` and
``data-images-loaded``, so a headless browser can check the page rendered.
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Iterable, Sequence
from html import escape
from pathlib import Path
from typing import Any

from snakebot.errors import SnakegpError
from snakebot.reading import read_bytes, read_text
from snakebot.report.adapt import (
    SweepStats,
    arm_label,
    banner,
    beyond_paper,
    extension_tables,
    paired_table,
    recovery_table,
    sweep_stats,
)
from snakebot.report.evolve import runs_table
from snakebot.report.gait import ANALYSIS_NAME
from snakebot.report.mechanism import mechanism_table
from snakebot.report.media import ANIMATIONS_DIR
from snakebot.report.programs import ACTUATOR, LEGEND, BestProgram, clamp_note, run_caption
from snakebot.report.tables import to_html
from snakebot.store.directory import CONFIG_NAME, ExperimentDir
from snakebot.store.files import write_atomic

REPORT_NAME = "report.html"
#: Figure formats by preference: a figure saved as PNG and SVG is embedded once, as PNG.
_FIGURE_TYPES = {".png": "image/png", ".svg": "image/svg+xml"}

_STYLE = """
body { font-family: sans-serif; max-width: 72rem; margin: 1rem auto; padding: 0 1rem;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6rem; } h2 { border-bottom: 1px solid #ccc; margin-top: 2rem; }
h3 { margin-bottom: 0.3rem; }
table { border-collapse: collapse; margin: 0.5rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.5rem; text-align: left;
         vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.media { display: flex; flex-wrap: wrap; gap: 0.75rem; align-items: flex-start; }
figure { margin: 0; max-width: 35rem; }
figure img { width: 100%; height: auto; border: 1px solid #eee; }
figure.animation { max-width: 100%; }
figure.animation img { width: auto; max-width: 100%; }
/* a table wider than the page scrolls sideways inside it (the mechanism table) */
table { display: block; max-width: 100%; overflow-x: auto; }
.wide { overflow-x: auto; }
.wide td:first-child { white-space: nowrap; }
section.run { border-top: 1px solid #ddd; margin-top: 1.5rem; }
figcaption { font-size: 0.8rem; color: #555; }
code, pre { font-family: monospace; font-size: 0.85rem; }
table.forms td:first-child { white-space: nowrap; color: #555; }
table.forms code { white-space: pre-wrap; word-break: break-all; }
.note { color: #555; font-size: 0.9rem; }
.banner { background: #fff3cd; border: 1px solid #e0c36a; padding: 0.5rem 0.75rem; }
details pre { background: #f7f7f7; padding: 0.5rem; overflow-x: auto; }
"""

# Sets data-rendered="ok" only if every image decoded; records the counts, and
# whether anything makes the page itself wider than the window (data-page-overflow).
_SCRIPT = """
window.addEventListener("load", function () {
  var root = document.documentElement;
  document.body.dataset.pageOverflow = String(root.scrollWidth > root.clientWidth);
  var images = Array.prototype.slice.call(document.images);
  var loaded = images.filter(function (i) { return i.complete && i.naturalWidth > 0; });
  document.body.dataset.images = String(images.length);
  document.body.dataset.imagesLoaded = String(loaded.length);
  document.body.dataset.rendered = loaded.length === images.length ? "ok" : "failed";
});
"""


def write_html_report(
    exp: ExperimentDir,
    summary: dict[str, Any],
    programs: Sequence[BestProgram],
    stats: SweepStats | None = None,
) -> Path:
    """Write DIR/report.html atomically from what the directory holds; returns its path.
    ``stats``: an adapt experiment's :func:`sweep_stats` when the caller has them."""
    path = exp.path / REPORT_NAME
    write_atomic(path, html_report(exp, summary, programs, stats))
    return path


def html_report(
    exp: ExperimentDir,
    summary: dict[str, Any],
    programs: Sequence[BestProgram],
    stats: SweepStats | None = None,
) -> str:
    """The page of :func:`write_html_report`."""
    config = exp.config()
    keys = [p.key for p in programs]
    figures = embedded_figures(exp.path)
    by_run, general = figures_by_run(figures, keys)
    animations = {p.stem: p for p in sorted((exp.path / ANIMATIONS_DIR).glob("*.gif"))}
    title = f"snakegp {exp.kind} experiment: {config.name}"
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{escape(title)}</title>",
        f"<style>{_STYLE}</style>",
        f"<script>{_SCRIPT}</script>",
        "</head><body>",
        f"<h1>{escape(title)}</h1>",
        f'<p class="note">Directory <code>{escape(str(exp.path))}</code>.</p>',
    ]
    if warning := banner(exp):
        parts.append(
            f'<p class="banner">{_inline_code(warning.strip("> *").replace("**", ""))}</p>'
        )
    parts += _manifest_section(exp, config.seed)
    if exp.kind == "adapt":
        parts += _adapt_tables(exp, summary, stats if stats is not None else sweep_stats(exp))
    else:
        parts += _evolve_table(exp, summary)
    if general:
        parts += ["<h2>Figures</h2>", _media(_figure(exp.path, f) for f in general)]
    parts += _gait_analysis(exp.path)
    parts += _runs_section(exp.path, programs, by_run, animations, config.physics.angle_limit)
    extra_gifs = [p for stem, p in animations.items() if stem not in keys]
    if extra_gifs:
        other = (_figure(exp.path, p, "animation") for p in extra_gifs)
        parts += ["<h2>Other animations</h2>", _media(other)]
    parts += ["</body></html>", ""]
    return "\n".join(parts)


# -- pieces -----------------------------------------------------------------------------


def _manifest_section(exp: ExperimentDir, seed: int) -> list[str]:
    manifest = exp.manifest()
    rows = [("seed", manifest.get("seed", seed))]
    for key in (
        "snakegp_version",
        "git_commit",
        "ode_version",
        "python",
        "numpy",
        "host",
        "platform",
        "started_at",
        "finished_at",
        "healthy",
        "fh",
        "damage",
        "gstar",
    ):
        if key in manifest:
            value = manifest[key]
            rows.append((key, json.dumps(value) if isinstance(value, dict | list) else value))
    if "command" in manifest:
        rows.append(("command", " ".join(str(a) for a in manifest["command"])))
    out = ["<h2>Experiment</h2>", _table(["", ""], rows, header=False)]
    physics = manifest.get("physics")
    if isinstance(physics, dict):
        out += ["<h3>Physics</h3>", _table(["setting", "value"] * 3, _in_columns(physics, 3))]
    config_path = exp.path / CONFIG_NAME
    if config_path.is_file():
        try:
            text = read_text(config_path, "config")
        except SnakegpError as exc:
            text = str(exc)
        out.append(f"<details><summary>config.yaml</summary><pre>{escape(text)}</pre></details>")
    return out


def _in_columns(settings: dict[str, Any], columns: int) -> list[tuple[str, ...]]:
    """(name, value) pairs laid out down ``columns`` column pairs, so a long list stays short."""
    items = [(str(k), str(v)) for k, v in settings.items()]
    height = -(-len(items) // columns)
    rows = []
    for i in range(height):
        row: tuple[str, ...] = ()
        for c in range(columns):
            row += items[i + c * height] if i + c * height < len(items) else ("", "")
        rows.append(row)
    return rows


def _evolve_table(exp: ExperimentDir, summary: dict[str, Any]) -> list[str]:
    out = ["<h2>Runs</h2>", to_html(runs_table(exp))]
    notes = [summary.get("summary")]
    if "evaluations_requested" in summary:
        notes.append(
            f"evaluations: {summary['evaluations_requested']} requested, "
            f"{summary['evaluations_simulated']} simulated"
        )
    out += [f'<p class="note">{escape(str(n))}</p>' for n in notes if n]
    return out


def _adapt_tables(exp: ExperimentDir, summary: dict[str, Any], stats: SweepStats) -> list[str]:
    fh, levels = stats
    out = ["<h2>Recovery</h2>"]
    if levels:
        out.append(to_html(recovery_table(levels, fh)))
        out += ["<h2>Paired tests and power</h2>", to_html(paired_table(levels))]
    diagnostics = {int(k): v for k, v in (summary.get("mechanism") or {}).items()}
    beyond = extension_tables(levels, diagnostics)
    if beyond:
        names = ", ".join(arm_label(arm) for arm in beyond_paper(levels))
        out.append(f"<h2>Beyond the paper{': ' + escape(names) if names else ''}</h2>")
        out += [to_html(t) for t in beyond]
    if diagnostics:
        out += ["<h2>How the grammar was used</h2>", to_html(mechanism_table(diagnostics))]
    out.append(
        f'<p class="note">Fh (healthy best fitness) = {escape(_number(fh))}; evaluations: '
        f"{summary.get('evaluations_requested')} requested, "
        f"{summary.get('evaluations_simulated')} simulated; recovery.csv holds every number.</p>"
    )
    return out


def _gait_analysis(directory: Path) -> list[str]:
    analysis = _read_json(directory / ANALYSIS_NAME)
    if not analysis or not analysis.get("runs"):
        return []
    runs = analysis["runs"]
    columns = ["run"] + [
        k
        for k, v in runs[0].items()
        if k not in ("run", "figures") and not isinstance(v, list | dict)
    ]
    rows = [tuple(r.get(c) for c in columns) for r in runs]
    return [
        "<h2>Gait analysis</h2>",
        f'<p class="note">{escape(str(analysis.get("summary", "")))} ({ANALYSIS_NAME}; '
        "the figures are with each run below).</p>",
        f'<div class="wide">{_table(columns, rows)}</div>',
    ]


def _runs_section(
    directory: Path,
    programs: Sequence[BestProgram],
    by_run: dict[str, list[Path]],
    animations: dict[str, Path],
    limit: float,
) -> list[str]:
    out = ["<h2>Best-of-run programs</h2>"]
    if not programs:
        return out + ["<p>No finished run.</p>"]
    grid = programs[0].forms
    legend = LEGEND.format(last_step=grid.steps - 1, last_joint=grid.joints - 1)
    out.append(f'<p class="note">{_inline_code(legend)}</p>')
    for program in programs:
        out.append(
            f'<section class="run"><h3 id="{escape(program.key)}">'
            f"{escape(program.key)}: {escape(run_caption(program))}</h3>"
        )
        for form in program.forms.expressions():
            label = "simplified" if form.simplified_ok else "as built"
            rows = [("S-expression", form.sexpr), ("infix", form.infix), (label, form.simplified)]
            cells = "".join(
                f"<tr><td>{name}</td><td><code>{escape(text)}</code></td></tr>"
                for name, text in rows
            )
            out += [
                f"<p><b>{form.expression}</b> ({ACTUATOR[form.expression]}; "
                f"{escape(clamp_note(form, limit))})</p>",
                f'<table class="forms">{cells}</table>',
                f"<details><summary>LaTeX</summary><pre>{escape(form.latex)}</pre></details>",
            ]
        media = []
        if program.key in animations:
            media.append(_figure(directory, animations[program.key], "animation"))
        media += [_figure(directory, f) for f in by_run.get(program.key, [])]
        out += [_media(media), "</section>"]
    return out


# -- files ------------------------------------------------------------------------------


def embedded_figures(directory: Path) -> list[Path]:
    """Every figure under DIR/figures, one file per stem (PNG preferred), sorted."""
    root = directory / "figures"
    if not root.is_dir():
        return []
    chosen: dict[Path, Path] = {}
    for path in sorted(root.rglob("*")):
        suffix = path.suffix.lower()
        if suffix not in _FIGURE_TYPES or not path.is_file() or path.name.startswith("."):
            continue
        stem = path.with_suffix("")
        best = chosen.get(stem)
        order = list(_FIGURE_TYPES)
        if best is None or order.index(suffix) < order.index(best.suffix.lower()):
            chosen[stem] = path
    return sorted(chosen.values(), key=lambda p: (len(p.relative_to(root).parts), p))


def figures_by_run(
    figures: Iterable[Path], keys: Sequence[str]
) -> tuple[dict[str, list[Path]], list[Path]]:
    """Figures whose name holds a run key as a dash-separated part go with that run."""
    by_run: dict[str, list[Path]] = {}
    general: list[Path] = []
    for path in figures:
        stem = f"-{path.stem}-"
        owners = [k for k in keys if f"-{k}-" in stem]
        if owners:
            by_run.setdefault(max(owners, key=len), []).append(path)
        else:
            general.append(path)
    return by_run, general


def _figure(directory: Path, path: Path, kind: str = "figure") -> str:
    """An image file as an <img> with a data URI, captioned with its path in DIR."""
    mime = _FIGURE_TYPES.get(path.suffix.lower(), "image/gif")
    data = base64.b64encode(read_bytes(path, "figure")).decode("ascii")
    name = escape(str(path.relative_to(directory)))
    return (
        f'<figure class="{kind}"><img src="data:{mime};base64,{data}" alt="{name}">'
        f"<figcaption>{name}</figcaption></figure>"
    )


def _media(figures: Iterable[str]) -> str:
    return '<div class="media">' + "".join(figures) + "</div>"


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(read_text(path, "JSON", kind="json"))
    except (SnakegpError, json.JSONDecodeError, RecursionError):
        return None
    return data if isinstance(data, dict) else None


# -- formatting -------------------------------------------------------------------------


def _number(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return "-" if value is None else str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        return f"{value:.4g}" if abs(value) < 1e-3 or abs(value) >= 1e5 else f"{value:.3f}"
    return str(value)


def _table(columns: Sequence[str], rows: Iterable[Sequence[Any]], header: bool = True) -> str:
    head = "<tr>" + "".join(f"<th>{escape(c)}</th>" for c in columns) + "</tr>" if header else ""
    body = []
    for row in rows:
        cells = []
        for value in row:
            numeric = isinstance(value, int | float) and not isinstance(value, bool)
            cls = ' class="num"' if numeric else ""
            cells.append(f"<td{cls}>{escape(_number(value))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table>{head}{''.join(body)}</table>"


def _inline_code(text: str) -> str:
    """Escape ``text``, turning Markdown's `code` and *emphasis* into HTML."""
    pieces = escape(text).split("`")
    html = "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(pieces))
    chunks = html.split("*")
    if len(chunks) % 2 == 1:
        html = "".join(f"<em>{c}</em>" if i % 2 else c for i, c in enumerate(chunks))
    return html
