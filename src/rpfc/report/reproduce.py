"""Reproduce the paper: six flights, Tables 5-6 beside the paper, Figures 5-8, one HTML page."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rpfc.io import atomic_write_text, write_json
from rpfc.report.paper import ERRATA
from rpfc.report.tables import Cell, comparison_cells, table_csv, table_html, table_markdown
from rpfc.sim.result import FlightResult
from rpfc.sim.runner import simulate
from rpfc.sim.scenario import paper_scenario

__all__ = ["PAPER_RUNS", "Reproduction", "reproduce"]

#: The six flights, in the order of Tables 5-6.
PAPER_RUNS: tuple[tuple[str, int], ...] = tuple((c, k) for k in (1, 2, 3) for c in ("rpfc", "pfc"))


@dataclass
class Reproduction:
    """What :func:`reproduce` produced."""

    results: dict[tuple[str, int], FlightResult]
    cells: list[Cell]
    files: dict[str, Path] = field(default_factory=dict)
    flight_seconds: float = 0.0
    total_seconds: float = 0.0

    @property
    def passed(self) -> int:
        """Number of cells meeting their fidelity target."""
        return sum(c.passed for c in self.cells)

    def runs_json(self) -> dict[str, Any]:
        """``{"runs": [...]}`` in the documented shape."""
        return {"runs": [self.results[key].to_dict() for key in PAPER_RUNS if key in self.results]}


def run_paper_flights(
    engine: str = "auto",
    on_flight: Callable[[str, int, FlightResult], None] | None = None,
) -> dict[tuple[str, int], FlightResult]:
    """Fly the six paper scenarios; ``on_flight`` is called after each."""
    results: dict[tuple[str, int], FlightResult] = {}
    for ctrl, cond in PAPER_RUNS:
        r = simulate(paper_scenario(ctrl, cond), engine=engine)
        results[(ctrl, cond)] = r
        if on_flight is not None:
            on_flight(ctrl, cond, r)
    return results


def reproduce(
    out_dir: str | Path = "results",
    *,
    engine: str = "auto",
    figures: bool = True,
    on_flight: Callable[[str, int, FlightResult], None] | None = None,
) -> Reproduction:
    """Run the six flights and write tables, figures and ``report.html`` into ``out_dir``.

    Files: ``table5.md``, ``table6.md``, ``tables.csv`` (every cell), ``runs.json``,
    ``fig5_condition1.png`` .. ``fig7_condition3.png``, ``fig8_rotors.png``,
    ``report.html``. Each is written atomically.
    """
    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = run_paper_flights(engine, on_flight)
    flight_seconds = sum(r.elapsed for r in results.values())
    cells = comparison_cells({k: {"ise": r.ise, "msv": r.msv} for k, r in results.items()})
    rep = Reproduction(results=results, cells=cells, flight_seconds=flight_seconds)
    files = rep.files
    files["table5"] = atomic_write_text(out / "table5.md", _md_doc(cells, 5))
    files["table6"] = atomic_write_text(out / "table6.md", _md_doc(cells, 6))
    files["csv"] = atomic_write_text(out / "tables.csv", table_csv(cells))
    files["runs"] = write_json(out / "runs.json", rep.runs_json())
    figure_files: list[tuple[str, Path]] = []
    if figures:
        from rpfc.report.plots import figure_condition, figure_rotors, save_figure

        titles = {1: "nominal", 2: "constant disturbance", 3: "periodic disturbance"}
        for cond in (1, 2, 3):
            fig = figure_condition(results[("rpfc", cond)], results[("pfc", cond)], cond)
            name = f"fig{4 + cond}_condition{cond}"
            files[name] = save_figure(fig, out / f"{name}.png")
            figure_files.append(
                (
                    f"Figure {4 + cond}: Condition {cond} ({titles[cond]}) - RPFC (left) "
                    "beside PFC (right); command dashed",
                    files[name],
                )
            )
        fig = figure_rotors(results)
        files["fig8_rotors"] = save_figure(fig, out / "fig8_rotors.png")
        figure_files.append(
            ("Figure 8: rotor speeds, RPFC (left) and PFC (right)", files["fig8_rotors"])
        )
    from rpfc.report.html import write_report

    scen = paper_scenario("rpfc", 2).to_dict()
    settings = {k: scen[k] for k in ("simulation", "vehicle", "command", "controller")}
    settings["disturbance (Conditions 2-3, body frame)"] = scen["disturbance"]
    used = sorted({r.engine for r in results.values()})
    settings["engine"] = ", ".join(used)
    notes = [
        f"{rep.passed} of {len(cells)} cells meet their fidelity target "
        "(PFC ISE cells >= 0.1 within 1 %; RPFC x, y within 5 %, z within 10 %, attitude "
        ">= 0.1 within 25 %; cells < 0.1 within 0.05 absolute; every MSV within 0.01 %).",
        "Known gap: the paper's RPFC is slightly slower than its PFC even in the nominal "
        "case (x, y ISE +2.7 %), which nothing in the text explains; the ISE in x and y is "
        "almost pure steady tracking lag set by the u0 gains alone. rpfc does not tune "
        "towards it (see docs/fidelity.md).",
        f"Flights took {flight_seconds:.3f} s in total with the {', '.join(used)} engine.",
    ]
    files["report"] = write_report(
        out / "report.html",
        title="rpfc — reproduction of Masuda & Uchiyama (2025), Tables 5-6 and Figures 5-8",
        tables=[
            ("Table 5: ISE, paper vs rpfc", table_html(cells, 5)),
            ("Table 6: MSV of the rotor speeds, (rad/s)^2, paper vs rpfc", table_html(cells, 6)),
        ],
        figures=figure_files,
        settings=settings,
        errata=ERRATA,
        notes=notes,
    )
    rep.total_seconds = time.perf_counter() - start
    return rep


def _md_doc(cells: list[Cell], table: int) -> str:
    title = (
        "Table 5: ISE of position and Euler angles"
        if table == 5
        else "Table 6: mean squared rotor speed, (rad/s)^2"
    )
    missed = [c for c in cells if c.table == table and not c.passed]
    foot = (
        "All cells meet their fidelity target."
        if not missed
        else f"{len(missed)} cell(s) marked ✗ miss their fidelity target."
    )
    return (
        f"# {title}\n\nPaper vs rpfc; diff = (rpfc - paper) / paper.\n\n"
        + table_markdown(cells, table)
        + f"\n{foot}\n"
    )
