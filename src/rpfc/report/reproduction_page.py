"""The reproduction's interactive page: the six paper flights with Tables 5-6 and errata."""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["write_reproduction_page"]


def write_reproduction_page(rep: Any, out: Path) -> Path:
    """Save the six paper flights under ``out/flights/`` and write ``out/interactive.html``.

    Parameters
    ----------
    rep : rpfc.report.reproduce.Reproduction
        The reproduction (its flights, cells and written files).
    out : pathlib.Path
        The reproduction's output folder.

    Returns
    -------
    pathlib.Path
        The interactive page written.
    """
    from concurrent.futures import ThreadPoolExecutor

    from rpfc.report.pages import FLIGHTS_DIR, save_flight_files, write_flights_page
    from rpfc.report.paper import ERRATA
    from rpfc.report.reproduce import PAPER_RUNS
    from rpfc.report.settings import paper_settings
    from rpfc.report.tables import table_html

    links: list[tuple[str, Any]] = [(f"{k}: {p.name}", p) for k, p in rep.files.items()]
    runs = [key for key in PAPER_RUNS if key in rep.results]
    flights = {f"{c.upper()}, Condition {n}": rep.results[(c, n)] for c, n in runs}
    # two threads: one compresses (zlib lets go of the GIL) while the other formats text
    with ThreadPoolExecutor(max_workers=2) as pool:
        saved = pool.map(
            lambda run: save_flight_files(
                rep.results[run], out / FLIGHTS_DIR, f"{run[0]}-condition{run[1]}", ".csv.gz"
            ),
            runs,
        )
        for files in saved:  # in the runs' order
            links += files
    return write_flights_page(
        flights,
        out / "interactive.html",
        title="rpfc — the paper's six flights, interactive (Masuda & Uchiyama 2025)",
        notes=[
            f"{rep.passed} of {len(rep.cells)} cells meet their fidelity target; the static "
            "report with Figures 5-8 is report.html beside this page."
        ],
        tables=[
            ("Table 5: ISE, paper vs rpfc", table_html(rep.cells, 5)),
            (
                "Table 6: MSV of the rotor speeds, (rad/s)^2, paper vs rpfc",
                table_html(rep.cells, 6),
            ),
        ],
        errata=ERRATA,
        data_files=links,
        settings=paper_settings(", ".join(sorted({r.engine for r in rep.results.values()}))),
    )
