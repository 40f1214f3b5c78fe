"""The interactive pages: one flight, a comparison, the paper's six flights.

Each page is one self-contained HTML file (:func:`rpfc.report.html.render_report` with the
Plotly library inlined): the flight's outcome, the replay and the zoomable time series
(:mod:`rpfc.report.interactive`), the designed gains with the closed-loop eigenvalues and
spectral radius of each PFC/RPFC loop (:func:`rpfc.control.stability.closed_loop`), links
to the data files beside the page, and the settings that apply with their units. The
static PNG figures stay for papers (``--plot``, ``rpfc reproduce``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.report.figstyle import stop_time_text
from rpfc.report.html import write_report
from rpfc.report.interactive import plotly_head, time_series_html
from rpfc.report.replay_view import replay_html, sync_script
from rpfc.report.settings import scenario_settings
from rpfc.report.templating import Markup, macros
from rpfc.sim.activity import activity_lines
from rpfc.sim.result import FlightResult

__all__ = [
    "FLIGHTS_DIR",
    "design_html",
    "flight_summary_html",
    "interactive_sections",
    "save_flight_files",
    "write_comparison_page",
    "write_flight_page",
    "write_flights_page",
]


#: Where a folder's flights are saved (``NAME.npz``, ``NAME.csv`` or ``NAME.csv.gz``,
#: ``NAME.units.json``): ``rpfc compare --out``, ``rpfc reproduce``; ``rpfc view`` reads it.
FLIGHTS_DIR = "flights"


def save_flight_files(
    result: FlightResult, out_dir: Path, name: str, csv_suffix: str = ".csv"
) -> list[tuple[str, Path]]:
    """Save one flight as ``name.npz`` (reopened by ``rpfc view``), ``name.csv`` (with
    ``csv_suffix=".csv.gz"`` gzip-compressed) and its units sidecar ``name.units.json``
    in ``out_dir``; return the (label, file) links of a page."""
    npz = result.save(out_dir / f"{name}.npz")
    csv = result.to_csv(out_dir / f"{name}{csv_suffix}")
    units = out_dir / f"{name}.units.json"
    kind = "CSV, gzip" if csv_suffix.endswith(".gz") else "CSV"
    return [
        (f"{name}: time series ({kind})", csv),
        (f"{name}: column units and meanings (JSON)", units),
        (f"{name}: flight archive (NumPy .npz, FlightResult.load)", npz),
    ]


def _fragments() -> Any:
    """The macros of ``templates/pages.html.j2``."""
    return macros("pages.html.j2")


def _matrix(name: str, M: Any) -> Markup:
    A = np.atleast_2d(np.asarray(M, dtype=float))
    rows = [[f"{v:.6g}" for v in row] for row in A]
    return _fragments().matrix(name, A.shape, rows)


def _loop_design_html(loop: str, design: Any) -> Markup:
    from rpfc.control.pfc import PFCDesign
    from rpfc.control.rpfc import RPFCDesign
    from rpfc.control.stability import closed_loop

    if not isinstance(design, (PFCDesign, RPFCDesign)):
        return _fragments().baseline_loop(loop, type(design).__name__)
    rep = closed_loop(design)
    matrices = [_matrix("Kx, u0 = Kx x + Kc y_c", rep.Kx), _matrix("Kc", rep.Kc)]
    if isinstance(design, RPFCDesign):
        matrices.append(_matrix("Ksigma, u1 = Ksigma sigma", design.Ksigma))
    eigenvalues = [
        (
            f"{abs(z):.6f}",
            f"{z.real:+.6f} {z.imag:+.6f}j",
            f"{s.real:+.4f} {s.imag:+.4f}j" if np.isfinite(s.real) else "-inf",
        )
        for z, s in zip(rep.eigenvalues, rep.continuous_poles, strict=True)
    ]
    return _fragments().loop_design(
        loop,
        rep.kind.upper(),
        rep.verdict,
        f"{rep.spectral_radius:.6f}",
        f"{rep.dt:g}",
        matrices,
        eigenvalues,
    )


def design_html(scenario: Any) -> Markup:
    """The designed gains, closed-loop eigenvalues and spectral radius of both loops.

    Examples
    --------
    >>> import rpfc
    >>> frag = design_html(rpfc.paper_scenario("rpfc", 1))
    >>> "translational loop: RPFC, STABLE" in frag, "Ksigma" in frag
    (True, True)
    """
    try:
        fc = scenario.flight_controller()
    except Exception as exc:  # a baseline needing an extra, a design error: say so
        return _fragments().design_error(str(exc))
    return _loop_design_html("translational", fc.translational) + _loop_design_html(
        "rotational", fc.rotational
    )


def flight_summary_html(result: FlightResult) -> Markup:
    """The outcome of one flight: status (with the stop time), ISE, MSV, engine.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> r = rpfc.simulate(rpfc.paper_scenario("pfc", 1).replace(
    ...     simulation=SimulationSettings(duration=0.5)))
    >>> "<td>status</td><td>ok</td>" in flight_summary_html(r)
    True
    """
    status = {
        "text": result.status.value,
        "bad": not result.ok,
        "stopped": not result.ok and not result.flown,
        "step": result.status_step,
        "stop": "" if result.ok or result.flown else stop_time_text(result),
        "message": result.message,
    }
    rows = [
        ("controller", result.scenario.controller.kind.upper()),
        ("samples", f"{result.t.size} of {result.scenario.simulation.samples}"),
        ("ISE", ", ".join(f"{k} {v:.4g}" for k, v in result.ise.items())),
        ("MSV, (rad/s)^2", ", ".join(f"{k} {v:,.0f}" for k, v in result.msv.items())),
        ("engine", f"{result.engine}, {1e3 * result.elapsed:.1f} ms"),
    ]
    if result.rotor_saturated:
        share = ", ".join(f"{100 * v:.1f} %" for v in result.rotor_saturation)
        rows.append(("plant clipped the rotor commands (share of time per rotor)", share))
    rows += [("limits acted", line) for line in activity_lines(result.limit_activity)]
    rows += [("note", n) for n in result.notes]
    return _fragments().summary(status, rows)


#: Replay frames and points per curve of each flight on a page of several flights (the
#: reproduction's six): lighter than a single flight's page, so the page stays small
#: (about 0.4 MB per flight) and renders quickly; the data files keep every sample.
LIGHT_FRAMES = 81
LIGHT_POINTS = 1200


def interactive_sections(
    flights: Mapping[str, FlightResult],
    prefix: str = "1",
    *,
    light: bool = False,
) -> list[tuple[str, str]]:
    """``[("Replay", ...), ("Time series", ...)]`` of some flights, linked by the cursor;
    ``light``: fewer replay frames and points (:data:`LIGHT_FRAMES`, :data:`LIGHT_POINTS`),
    and the time series, too, drawn only when scrolled into view (the replay always is)."""
    rid, sid = f"replay-{prefix}", f"series-{prefix}"
    frames = {"max_frames": LIGHT_FRAMES} if light else {}
    points = {"max_points": LIGHT_POINTS} if light else {}
    return [
        (
            "Replay (drag to rotate, scroll to zoom)",
            replay_html(flights, rid, **frames, **points),
        ),
        (
            "Time series (drag to zoom, double-click to reset)",
            time_series_html(flights, sid, **points, lazy=light) + sync_script(rid, sid),
        ),
    ]


def _links(
    data_files: Sequence[tuple[str, str | os.PathLike[str]]], page: Path
) -> list[tuple[str, str]]:
    out = []
    for label, target in data_files:
        rel = os.path.relpath(Path(target).resolve(), page.resolve().parent)
        out.append((f"{label}: {Path(rel).as_posix()}", Path(rel).as_posix()))
    return out


def write_flight_page(
    result: FlightResult,
    path: str | os.PathLike[str],
    *,
    data_files: Sequence[tuple[str, str | os.PathLike[str]]] = (),
    title: str | None = None,
    extra_sections: Sequence[tuple[str, str]] = (),
) -> Path:
    """Write the interactive page of one flight.

    Parameters
    ----------
    result : FlightResult
    path : str or path-like
        Target ``.html``; written atomically.
    data_files : sequence of (label, file)
        Files to link (relative links are made from the page's folder).
    title : str, optional
        Page title (default: the scenario's name and status).
    extra_sections : sequence of (title, html_fragment)
        Trusted fragments appended as sections.

    Returns
    -------
    pathlib.Path
    """
    page = Path(path)
    name = result.scenario.name
    head = title or f"rpfc — {name}: {result.status.value}"
    return write_report(
        page,
        title=head,
        sections_first=[
            ("Outcome", flight_summary_html(result)),
            *interactive_sections({result.scenario.controller.kind: result}),
            ("Design: gains and closed-loop eigenvalues", design_html(result.scenario)),
        ],
        extra_sections=extra_sections,
        data_files=_links(data_files, page),
        settings=scenario_settings(result.scenario) | {"engine": result.engine},
        head=plotly_head(),
    )


def write_flights_page(
    flights: Mapping[str, FlightResult],
    path: str | os.PathLike[str],
    *,
    title: str,
    notes: Sequence[str] = (),
    tables: Sequence[tuple[str, str]] = (),
    data_files: Sequence[tuple[str, str | os.PathLike[str]]] = (),
    extra_sections: Sequence[tuple[str, str]] = (),
    errata: Sequence[tuple[str, str]] = (),
    settings: Mapping[str, Any] | None = None,
) -> Path:
    """Write one page for several separate flights (e.g. the paper's six): the tables
    first, then per flight its outcome, replay, time series and design, one after the other.
    """
    from rpfc.report.html import render_tables

    page = Path(path)
    sections: list[tuple[str, str]] = [("Tables", render_tables(tables))] if tables else []
    for j, (label, r) in enumerate(flights.items(), start=1):
        inner = interactive_sections({r.scenario.controller.kind: r}, str(j), light=True)
        body = _fragments().flight_block(flight_summary_html(r), inner, design_html(r.scenario))
        sections.append((label, body))
    return write_report(
        page,
        title=title,
        notes=notes,
        errata=errata,
        sections_first=sections,
        extra_sections=extra_sections,
        data_files=_links(data_files, page),
        settings=settings,
        head=plotly_head(),
    )


def write_comparison_page(
    cmp: Any,
    path: str | os.PathLike[str],
    *,
    table_html: str = "",
    table_caption: str = "",
    data_files: Sequence[tuple[str, str | os.PathLike[str]]] = (),
) -> Path:
    """Write the interactive page of a :class:`~rpfc.report.compare.Comparison`: every
    controller's vehicle in one replay, the signals overlaid, each controller's outcome.
    ``table_caption`` says what the table's cells hold
    (:func:`rpfc.report.compare.ratio_caption`)."""
    page = Path(path)
    outcomes = _fragments().outcomes(
        [(k.upper(), flight_summary_html(r)) for k, r in cmp.results.items()]
    )
    sections = [
        (f"Metrics: {table_caption}" if table_caption else "Metrics", table_html),
        *interactive_sections(cmp.results),
        ("Outcomes", outcomes),
    ]
    return write_report(
        page,
        title=f"rpfc — {cmp.scenario.name}: controllers compared",
        sections_first=[s for s in sections if s[1]],
        data_files=_links(data_files, page),
        settings=scenario_settings(cmp.scenario),
        head=plotly_head(),
    )
