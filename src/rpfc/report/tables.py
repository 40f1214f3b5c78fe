"""Tables 5 and 6 of the paper beside this package's values, as rows, Markdown, CSV and HTML."""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from rpfc.report.paper import PAPER_ISE, PAPER_MSV, Tolerance, ise_tolerance, msv_tolerance
from rpfc.report.templating import Markup, render
from rpfc.sim.metrics import ISE_KEYS, MSV_KEYS

if TYPE_CHECKING:
    from rich.table import Table

__all__ = ["Cell", "comparison_cells", "table_csv", "table_html", "table_markdown"]

#: Output labels as the paper prints them.
LABELS = {
    "x": "x",
    "y": "y",
    "z": "z",
    "phi": "Φ",
    "theta": "Θ",
    "psi": "Ψ",
    "omega1": "Ω1",
    "omega2": "Ω2",
    "omega3": "Ω3",
    "omega4": "Ω4",
}


@dataclass(frozen=True)
class Cell:
    """One table cell: paper value, ours, and whether the fidelity target is met.

    Examples
    --------
    >>> c = Cell(table=5, controller="pfc", condition=2, key="x", paper=2.0, ours=2.01,
    ...          tolerance=Tolerance(relative=0.01))
    >>> round(c.difference, 6), round(c.relative, 6), c.passed
    (0.01, 0.005, True)
    >>> Cell(5, "rpfc", 2, "phi", 0.0, 0.02, Tolerance(absolute=0.05)).relative is None
    True
    """

    table: int  # 5 (ISE) or 6 (MSV)
    controller: str
    condition: int
    key: str
    paper: float
    ours: float
    tolerance: Tolerance

    @property
    def difference(self) -> float:
        """ours - paper."""
        return self.ours - self.paper

    @property
    def relative(self) -> float | None:
        """(ours - paper) / paper, or None for a zero paper value."""
        return None if self.paper == 0 else self.difference / self.paper

    @property
    def passed(self) -> bool:
        """True if the cell meets its fidelity target."""
        return self.tolerance.accepts(self.ours, self.paper)


Metrics = Mapping[tuple[str, int], Mapping[str, Mapping[str, float]]]


def comparison_cells(metrics: Metrics) -> list[Cell]:
    """Cells of Tables 5 and 6 for the runs in ``metrics``.

    Parameters
    ----------
    metrics : mapping
        ``{(controller, condition): {"ise": {...}, "msv": {...}}}``.

    Examples
    --------
    >>> cells = comparison_cells({("pfc", 2): {"ise": dict(PAPER_ISE["pfc"][2]),
    ...                                         "msv": dict(PAPER_MSV["pfc"][2])}})
    >>> len(cells), all(c.passed for c in cells)
    (10, True)
    """
    cells: list[Cell] = []
    for (ctrl, cond), m in metrics.items():
        for key in ISE_KEYS:
            p = PAPER_ISE[ctrl][cond][key]
            cells.append(
                Cell(5, ctrl, cond, key, p, float(m["ise"][key]), ise_tolerance(ctrl, key, p))
            )
        for key in MSV_KEYS:
            p = PAPER_MSV[ctrl][cond][key]
            cells.append(Cell(6, ctrl, cond, key, p, float(m["msv"][key]), msv_tolerance()))
    return cells


def _fmt(v: float, table: int) -> str:
    return f"{v:,.0f}" if table == 6 else f"{v:.3f}"


def _rel(c: Cell) -> str:
    if c.relative is None:
        return f"{c.difference:+.3f} abs"
    digits = 4 if c.table == 6 else 2
    return f"{100 * c.relative:+.{digits}f} %"


HEADER = (
    "Condition",
    "Output",
    "RPFC paper",
    "RPFC rpfc",
    "RPFC diff",
    "PFC paper",
    "PFC rpfc",
    "PFC diff",
)


def _rows(cells: Sequence[Cell], table: int) -> list[list[str]]:
    by = {(c.controller, c.condition, c.key): c for c in cells if c.table == table}
    keys = ISE_KEYS if table == 5 else MSV_KEYS
    conds = sorted({c.condition for c in cells if c.table == table})
    rows = []
    for cond in conds:
        for key in keys:
            row = [str(cond), LABELS[key]]
            for ctrl in ("rpfc", "pfc"):
                c = by.get((ctrl, cond, key))
                if c is None:
                    row += ["", "", ""]
                else:
                    mark = "" if c.passed else " ✗"
                    row += [_fmt(c.paper, table), _fmt(c.ours, table), _rel(c) + mark]
            rows.append(row)
    return rows


def table_markdown(cells: Sequence[Cell], table: int) -> str:
    """Markdown table (Table 5 or 6) with paper, ours and the relative difference.

    Examples
    --------
    >>> cells = comparison_cells({("pfc", 1): {"ise": dict(PAPER_ISE["pfc"][1]),
    ...                                         "msv": dict(PAPER_MSV["pfc"][1])}})
    >>> print(table_markdown(cells, 6).splitlines()[2])
    | 1 | Ω1 |  |  |  | 245,167 | 245,167 | +0.0000 % |
    """
    rows = _rows(cells, table)
    out = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def table_csv(cells: Sequence[Cell]) -> str:
    """Every cell as a CSV row (machine-readable, full precision).

    Examples
    --------
    >>> table_csv([]).splitlines()[0]
    'table,controller,condition,output,paper,rpfc,difference,relative,tolerance,passed'
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        [
            "table",
            "controller",
            "condition",
            "output",
            "paper",
            "rpfc",
            "difference",
            "relative",
            "tolerance",
            "passed",
        ]
    )
    for c in cells:
        w.writerow(
            [
                c.table,
                c.controller,
                c.condition,
                c.key,
                repr(c.paper),
                repr(c.ours),
                repr(c.difference),
                "" if c.relative is None else repr(c.relative),
                str(c.tolerance),
                c.passed,
            ]
        )
    return buf.getvalue()


def table_html(cells: Sequence[Cell], table: int) -> Markup:
    """HTML table for the report (the template escapes every text); cells that miss
    their target are marked.

    Examples
    --------
    >>> table_html([], 5).startswith("<table")
    True
    """
    rows = [
        [
            {"text": v, "cls": "miss" if v.endswith("✗") else "", "right": i >= 2}
            for i, v in enumerate(r)
        ]
        for r in _rows(cells, table)
    ]
    return render("table.html.j2", cls="paper-table", head=HEADER, rows=rows)


def rich_table(cells: Sequence[Cell], table: int, title: str) -> Table:
    """A :class:`rich.table.Table` for the terminal (every text is plain: never markup).

    Examples
    --------
    >>> t = rich_table([], 5, "[/] not markup")
    >>> str(t.title)
    '[/] not markup'
    """
    from rich.table import Table
    from rich.text import Text

    t = Table(title=Text(title), title_justify="left")
    for i, h in enumerate(HEADER):
        t.add_column(Text(h), justify="left" if i < 2 else "right")
    for r in _rows(cells, table):
        t.add_row(*[Text(v, style="red" if v.endswith("✗") else "") for v in r])
    return t
