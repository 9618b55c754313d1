"""Tables of results, made once as rows; Markdown, CSV and HTML renderers on top.

A :class:`Table` holds typed cell values (numbers stay numbers, a missing value
is None), so the CSV keeps full precision and empty cells, while Markdown and
HTML format them for reading. The terminal renderer is the CLI's
(``cli/render.py``).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from html import escape
from typing import Any

Cell = str | int | float | None


@dataclass(frozen=True)
class Column:
    """A column of a :class:`Table`: its header for readers, its CSV key and its decimals."""

    name: str  # header, as a reader sees it
    key: str  # CSV header: a stable, machine-friendly name
    digits: int = 2  # decimals when formatted for reading


@dataclass
class Table:
    """A titled table of typed rows, with notes printed under it."""

    title: str
    columns: list[Column]
    rows: list[list[Cell]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def add(self, *cells: Cell) -> None:
        """Append a row, one cell per column (a ValueError otherwise)."""
        if len(cells) != len(self.columns):
            raise ValueError(f"{self.title}: {len(cells)} cells for {len(self.columns)} columns")
        self.rows.append(list(cells))

    def formatted(self) -> list[list[str]]:
        """Every cell as text for reading (numbers rounded per column, None as "-")."""
        return [
            [
                format_cell(value, column.digits)
                for value, column in zip(row, self.columns, strict=True)
            ]
            for row in self.rows
        ]


def format_cell(value: Cell, digits: int = 2) -> str:
    """A cell for reading: ``-`` when missing, yes/no, numbers to ``digits`` decimals (tiny
    ones in significant digits, so they do not read as 0)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value != 0 and abs(value) < 10 ** -(digits + 1):
            return f"{value:.{max(1, digits)}g}"
        return f"{value:.{digits}f}"
    return str(value)


def to_markdown(table: Table) -> str:
    """The table as Markdown, its notes under it."""
    head = "| " + " | ".join(c.name for c in table.columns) + " |"
    rule = "|" + "|".join("---" for _ in table.columns) + "|"
    body = ["| " + " | ".join(cells) + " |" for cells in table.formatted()]
    notes = [""] + table.notes if table.notes else []
    return "\n".join([head, rule, *body, *notes]) + "\n"


def to_csv(table: Table) -> str:
    """Machine-readable: stable keys as header, numbers at full precision, empty = missing."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([c.key for c in table.columns])
    for row in table.rows:
        writer.writerow(["" if _missing(v) else v for v in row])
    return out.getvalue()


def to_html(table: Table) -> str:
    """The table as an HTML ``<table>`` (numbers in cells of class ``num``), its notes
    as paragraphs after it."""
    head = "".join(f"<th>{escape(c.name)}</th>" for c in table.columns)
    body = []
    for row, cells in zip(table.rows, table.formatted(), strict=True):
        tds = []
        for value, text in zip(row, cells, strict=True):
            numeric = isinstance(value, int | float) and not isinstance(value, bool)
            attribute = ' class="num"' if numeric else ""
            tds.append(f"<td{attribute}>{escape(text)}</td>")
        body.append("<tr>" + "".join(tds) + "</tr>")
    notes = "".join(f'<p class="note">{escape(n)}</p>' for n in table.notes)
    return f"<table><tr>{head}</tr>{''.join(body)}</table>{notes}"


def _missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))
