"""Reproduce the paper: six flights, Tables 5-6 beside the paper, Figures 5-8, one HTML page."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rpfc.io import atomic_write_text, ensure_dir, write_json
from rpfc.report.explain import (
    AS_RUN_TRANSLATIONAL_T,
    GapExplanation,
    RunVariant,
    explain_gap,
    explain_html,
    explain_markdown,
    run_variant,
)
from rpfc.report.paper import ERRATA
from rpfc.report.tables import Cell, comparison_cells, table_csv, table_html, table_markdown
from rpfc.sim.presets import paper_scenario
from rpfc.sim.result import FlightResult
from rpfc.sim.runner import simulate

OnFlight = Callable[[str, int, FlightResult], None]

__all__ = [
    "PAPER_RUNS",
    "Reproduction",
    "flight_count",
    "reproduce",
    "run_label",
    "run_paper_flights",
]

#: The six flights, in the order of Tables 5-6.
PAPER_RUNS: tuple[tuple[str, int], ...] = tuple((c, k) for k in (1, 2, 3) for c in ("rpfc", "pfc"))


@dataclass
class Reproduction:
    """What :func:`reproduce` produced.

    ``variant`` is the run variant the cells were computed under ("paper": the text's
    reading); ``explanation`` the decomposition of the RPFC gap (``explain=True``).
    """

    results: dict[tuple[str, int], FlightResult]
    cells: list[Cell]
    files: dict[str, Path] = field(default_factory=dict)
    flight_seconds: float = 0.0
    total_seconds: float = 0.0
    variant: RunVariant = field(default_factory=lambda: run_variant("paper"))
    explanation: GapExplanation | None = None

    @property
    def passed(self) -> int:
        """Number of cells meeting their fidelity target."""
        return sum(c.passed for c in self.cells)

    def runs_json(self) -> dict[str, Any]:
        """``{"runs": [...]}`` in the documented shape; under a variant other than
        "paper" the runs it changes carry ``"variant"`` and its ``"ise"``."""
        runs = []
        for key in PAPER_RUNS:
            if key not in self.results:
                continue
            r = self.results[key]
            record = r.to_dict()
            if self.variant.changes(key[0]):
                record["variant"] = self.variant.name
                record["ise"] = self.variant.ise(r)
            runs.append(record)
        return {"runs": runs}

    def metrics(self) -> dict[tuple[str, int], dict[str, dict[str, float]]]:
        """``{(controller, condition): {"ise": ..., "msv": ...}}`` under the variant."""
        return {k: {"ise": self.variant.ise(r), "msv": r.msv} for k, r in self.results.items()}


def run_paper_flights(
    engine: str = "auto",
    on_flight: OnFlight | None = None,
    *,
    variant: str | RunVariant = "paper",
) -> dict[tuple[str, int], FlightResult]:
    """Fly the six paper scenarios; ``on_flight`` is called after each.

    ``variant`` (:data:`rpfc.report.explain.RUN_VARIANTS`) changes the RPFC runs only;
    the default, "paper", flies the paper presets as they are.
    """
    v = run_variant(variant)
    results: dict[tuple[str, int], FlightResult] = {}
    for ctrl, cond in PAPER_RUNS:
        r = simulate(v.scenario(ctrl, cond), engine=engine)
        results[(ctrl, cond)] = r
        if on_flight is not None:
            on_flight(ctrl, cond, r)
    return results


def reproduce(
    out_dir: str | Path = "results",
    *,
    engine: str = "auto",
    figures: bool = True,
    on_flight: OnFlight | None = None,
    variant: str | RunVariant = "paper",
    explain: bool = False,
) -> Reproduction:
    """Run the six flights and write tables, figures and ``report.html`` into ``out_dir``.

    Files: ``table5.md``, ``table6.md``, ``tables.csv`` (every cell), ``runs.json``,
    ``fig5_condition1.png`` .. ``fig7_condition3.png``, ``fig8_rotors.png``,
    ``report.html``, and with ``explain`` ``explain.md``. Each is written atomically.

    Parameters
    ----------
    out_dir : str or path
        Output folder (created).
    engine : {"auto", "compiled", "python"}
        Simulator.
    figures : bool
        Write Figures 5-8.
    on_flight : callable, optional
        Called as ``on_flight(controller, condition, result)`` after each flight.
    variant : str
        Run variant of the tables (:data:`rpfc.report.explain.RUN_VARIANTS`): "paper"
        (default) is the text's reading; "rpfc-as-run" and its two pieces are
        diagnostics of the paper's RPFC runs and change those runs only.
    explain : bool
        Also decompose the RPFC gap (three more flights): ``explain.md`` and a section
        of ``report.html`` (:func:`rpfc.report.explain.explain_gap`).

    Raises
    ------
    ScenarioError
        For an unknown ``variant`` (before any flight).
    """
    start = time.perf_counter()
    v = run_variant(variant)
    out = ensure_dir(out_dir)
    results = run_paper_flights(engine, on_flight, variant=v)
    flight_seconds = sum(r.elapsed for r in results.values())
    rep = Reproduction(results=results, cells=[], flight_seconds=flight_seconds, variant=v)
    rep.cells = cells = comparison_cells(rep.metrics())
    extra_sections: list[tuple[str, str]] = []
    if explain:
        rep.explanation = _explanation(results, v, engine, on_flight)
        extra_sections.append(("The RPFC gap, decomposed", explain_html(rep.explanation)))
    files = rep.files
    files["table5"] = atomic_write_text(out / "table5.md", _md_doc(cells, 5, v))
    files["table6"] = atomic_write_text(out / "table6.md", _md_doc(cells, 6, v))
    files["csv"] = atomic_write_text(out / "tables.csv", table_csv(cells))
    files["runs"] = write_json(out / "runs.json", rep.runs_json())
    if rep.explanation is not None:
        files["explain"] = atomic_write_text(out / "explain.md", explain_markdown(rep.explanation))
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
    from rpfc.report.settings import paper_settings

    used = sorted({r.engine for r in results.values()})
    settings = paper_settings(", ".join(used))
    notes = [
        f"{rep.passed} of {len(cells)} cells meet their fidelity target "
        "(PFC ISE cells >= 0.1 within 1 %; RPFC x, y within 5 %, z within 10 %, attitude "
        ">= 0.1 within 25 %; cells < 0.1 within 0.05 absolute; every MSV within 0.01 %).",
        "Known gap: the paper's RPFC position cells lie above the text's reading by the "
        "same amount in every condition (x, y about 2.7 %, z about 7.7 %). It is "
        "decomposed by `rpfc reproduce --explain` (three extra initial samples in the ISE "
        f"sums, translational T = {AS_RUN_TRANSLATIONAL_T:g} s: diagnostic variant "
        "rpfc-as-run); rpfc keeps the "
        "text's reading and does not tune towards it (see docs/fidelity.md).",
        f"Flights took {flight_seconds:.3f} s in total with the {', '.join(used)} engine.",
    ]
    if v.name != "paper":
        notes.insert(
            0,
            f"Diagnostic run variant {v.name}: {v.description}. The PFC runs are the "
            "paper presets; this is not a reading of the text.",
        )
    files["report"] = write_report(
        out / "report.html",
        title="rpfc — reproduction of Masuda & Uchiyama (2025), Tables 5-6 and Figures 5-8"
        + ("" if v.name == "paper" else f" (diagnostic variant {v.name})"),
        tables=[
            ("Table 5: ISE, paper vs rpfc", table_html(cells, 5)),
            ("Table 6: MSV of the rotor speeds, (rad/s)^2, paper vs rpfc", table_html(cells, 6)),
        ],
        figures=figure_files,
        settings=settings,
        errata=ERRATA,
        notes=notes,
        extra_sections=extra_sections,
    )
    rep.total_seconds = time.perf_counter() - start
    return rep


def run_label(controller: str, condition: int, result: FlightResult) -> str:
    """``"RPFC condition 2"``, with what the flight changes against the paper preset:
    ``"RPFC condition 2 (translational T = 0.2142 s)"`` for a run of a diagnostic
    variant (``--explain``'s extra flights, ``--variant rpfc-as-run``).

    >>> from rpfc.report.explain import run_variant
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = run_variant("rpfc-as-run").scenario("rpfc", 1)
    >>> r = simulate(s.replace(simulation=SimulationSettings(duration=0.05)))
    >>> run_label("rpfc", 1, r)
    'RPFC condition 1 (translational T = 0.2142 s)'
    """
    label = f"{controller.upper()} condition {condition}"
    paper = paper_scenario(controller, condition).controller.translational
    flown = getattr(result.scenario.controller.translational, "time_constant", None)
    if flown is not None and flown != getattr(paper, "time_constant", None):
        label += f" (translational T = {flown:g} s)"
    return label


def flight_count(variant: str | RunVariant = "paper", explain: bool = False) -> int:
    """How many flights :func:`reproduce` flies with these arguments (for progress).

    Examples
    --------
    >>> flight_count(), flight_count(explain=True), flight_count("rpfc-as-run", explain=True)
    (6, 9, 12)
    """
    if not explain:
        return len(PAPER_RUNS)
    if run_variant(variant).translational_time_constant is None:
        return len(PAPER_RUNS) + 3  # the text's flights, then the three with the as-run T
    return 2 * len(PAPER_RUNS)  # the variant's flights, then the text's


def _explanation(
    results: dict[tuple[str, int], FlightResult],
    v: RunVariant,
    engine: str,
    on_flight: OnFlight | None,
) -> GapExplanation:
    """The decomposition, reusing the flights already flown where they fit."""
    if v.translational_time_constant is None:  # the RPFC runs are the text's flights
        return explain_gap(results, engine=engine, on_flight=on_flight)
    text = run_paper_flights(engine, on_flight)
    same = v.translational_time_constant == AS_RUN_TRANSLATIONAL_T
    tc = {c: r for (k, c), r in results.items() if k == "rpfc"} if same else None
    return explain_gap(text, engine=engine, time_constant_results=tc, on_flight=on_flight)


def _md_doc(cells: list[Cell], table: int, v: RunVariant) -> str:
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
    under = "" if v.name == "paper" else f" Diagnostic run variant {v.name}: {v.description}."
    return (
        f"# {title}\n\nPaper vs rpfc; diff = (rpfc - paper) / paper.{under}\n\n"
        + table_markdown(cells, table)
        + f"\n{foot}\n"
    )
