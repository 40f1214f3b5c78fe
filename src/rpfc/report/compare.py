"""Side-by-side comparison of controllers on one scenario (``rpfc compare``).

Metrics per controller: status, ISE per output, MSV per rotor, the chattering index
(total variation per second of the rotor commands, mean over rotors, and of the loop
outputs f_u and M_c, mean over axes), the per-step controller compute time (median and
p99 of the whole cascade step, Python engine), and each metric's ratio to RPFC.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from rpfc.errors import ScenarioError
from rpfc.report.figstyle import CONTROLLER_COLORS, stop_label
from rpfc.report.templating import Markup, render
from rpfc.sim.result import FlightResult
from rpfc.sim.runner import simulate
from rpfc.sim.scenario import CONTROLLER_KINDS, ControllerSpec, Scenario

__all__ = [
    "Comparison",
    "chattering",
    "check_controller_kinds",
    "compare",
    "comparison_from_flights",
    "comparison_markdown_html",
    "comparison_rows",
    "plot_comparison",
    "ratio_caption",
    "write_comparison",
]


def chattering(result: FlightResult) -> dict[str, float]:
    """Total variation per second: rotor commands (rad/s^2, mean over rotors), f_u (N/s)
    and M_c (N m/s), mean over axes.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 1).replace(
    ...     simulation=SimulationSettings(duration=1.0))
    >>> sorted(chattering(rpfc.simulate(s)))
    ['force', 'moment', 'rotor']
    """
    span = max(float(result.t[-1] - result.t[0]), result.scenario.simulation.dt)

    def tv(a: np.ndarray) -> float:
        return float(np.abs(np.diff(a, axis=0)).sum(axis=0).mean() / span) if len(a) > 1 else 0.0

    return {
        "rotor": tv(result.rotor_command),
        "force": tv(result.force),
        "moment": tv(result.moment),
    }


@dataclass
class Comparison:
    """Flights and metrics of :func:`compare`.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=0.5))
    >>> cmp = compare(s, ["pfc"])
    >>> list(cmp.results), cmp.results["pfc"].t.size
    (['pfc'], 51)
    >>> j = cmp.to_json()
    >>> j["scenario"], j["controllers"]["pfc"]["status"], j["controllers"]["pfc"]["ratio_to_rpfc"]
    ('paper-rpfc-condition2', 'ok', None)
    """

    scenario: Scenario
    results: dict[str, FlightResult]
    metrics: dict[str, dict[str, Any]] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """``{"controllers": {kind: {...}}}`` (the documented shape)."""
        return {"scenario": self.scenario.name, "controllers": self.metrics}


def _ratio(value: float, ref: float) -> float | None:
    if ref == 0 or not np.isfinite(ref):
        return None
    return float(value / ref)


def check_controller_kinds(controllers: Sequence[str]) -> None:
    """Raise :class:`~rpfc.errors.ScenarioError` unless ``controllers`` is a non-empty
    list of kinds of :data:`~rpfc.sim.kinds.CONTROLLER_KINDS`, none of them twice.

    >>> check_controller_kinds(["pid", "lqr"])
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: unknown controller(s) lqr; choose from pfc, rpfc, mpc, pid, ...
    """
    bad = [c for c in controllers if c not in CONTROLLER_KINDS]
    if bad:
        raise ScenarioError(
            f"unknown controller(s) {', '.join(bad)}; choose from {', '.join(CONTROLLER_KINDS)}"
        )
    if not controllers:
        raise ScenarioError("give at least one controller")
    twice = list(dict.fromkeys(c for i, c in enumerate(controllers) if c in controllers[:i]))
    if twice:
        raise ScenarioError(
            f"controllers: {', '.join(twice)} given twice; each controller is flown once"
        )


def compare(scenario: Scenario, controllers: list[str]) -> Comparison:
    """Fly ``scenario`` once per controller kind (both loops) and collect the metrics.

    Every flight uses the Python engine so that the per-step compute time is measured the
    same way for all controllers.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=0.5))
    >>> cmp = compare(s, ["pfc", "rpfc"])
    >>> [cmp.metrics[k]["status"] for k in ("pfc", "rpfc")]
    ['ok', 'ok']
    >>> cmp.metrics["rpfc"]["ratio_to_rpfc"]["ise"]["z"]
    1.0
    >>> sorted(cmp.metrics["pfc"]["step_time_us"])
    ['median', 'p99']
    >>> compare(s, ["lqr"])
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: unknown controller(s) lqr; choose from pfc, rpfc, mpc, pid, ...
    """
    check_controller_kinds(controllers)
    results: dict[str, FlightResult] = {}
    base = scenario.controller
    for kind in controllers:
        ctl = ControllerSpec(
            kind=kind, translational=_loop(base.translational), rotational=_loop(base.rotational)
        )
        results[kind] = simulate(scenario.replace(controller=ctl), engine="python", time_steps=True)
    return _with_metrics(Comparison(scenario=scenario, results=results))


def _with_metrics(cmp: Comparison) -> Comparison:
    """Fill ``cmp.metrics`` from its flights (the step time only where it was measured)."""
    for kind, r in cmp.results.items():
        st = r.step_time.get("controller")
        times = (
            {"median": float(np.median(st * 1e6)), "p99": float(np.percentile(st * 1e6, 99))}
            if st is not None and len(st)
            else {"median": float("nan"), "p99": float("nan")}
        )
        cmp.metrics[kind] = {
            "status": r.status.value,
            "status_time": r.status_time,
            "message": r.message,
            "ise": r.ise,
            "msv": r.msv,
            "chattering": chattering(r),
            "step_time_us": times,
            "rotor_saturated": r.rotor_saturated,
            "clipped_steps": r.clipped_steps,
        }
    ref = cmp.metrics.get("rpfc")
    for m in cmp.metrics.values():
        if ref is None:
            m["ratio_to_rpfc"] = None
            continue
        m["ratio_to_rpfc"] = {
            "ise": {k: _ratio(v, ref["ise"][k]) for k, v in m["ise"].items()},
            "msv": {k: _ratio(v, ref["msv"][k]) for k, v in m["msv"].items()},
            "chattering": {k: _ratio(v, ref["chattering"][k]) for k, v in m["chattering"].items()},
            "step_time_median": _ratio(m["step_time_us"]["median"], ref["step_time_us"]["median"]),
        }
    return cmp


def comparison_from_flights(flights: dict[str, FlightResult]) -> Comparison:
    """A :class:`Comparison` rebuilt from saved flights (``{kind: FlightResult}``, e.g.
    :meth:`FlightResult.load` of a comparison's ``flights/*.npz``). The step times are
    not saved, so they are NaN.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=0.5))
    >>> cmp = comparison_from_flights({"pfc": rpfc.simulate(s)})
    >>> cmp.metrics["pfc"]["status"], cmp.scenario.name
    ('ok', 'paper-rpfc-condition2')
    """
    if not flights:
        raise ScenarioError("no flights to compare")
    first = next(iter(flights.values()))
    return _with_metrics(Comparison(scenario=first.scenario, results=dict(flights)))


def _loop(settings: Any) -> Any:
    from dataclasses import replace

    return replace(settings, kind="")


#: One colour per controller kind (the same in every figure).
COLORS = CONTROLLER_COLORS


def plot_comparison(cmp: Comparison) -> Figure:
    """Every controller overlaid: x, y, z, Phi, Theta, Psi, all four rotor speeds, and the
    chattering index; commands black dashed.

    Layout (3 x 4): row 1 x, y, z (m, NED) and the chattering index (a horizontal bar per
    controller, rad/s^2, log scale, so the names never overlap); row 2 Phi, Theta, Psi
    (deg) and the legend; row 3 Omega_1..Omega_4 (rad/s). A failed flight ends with a
    cross at its stop, labelled in the legend with the time the CLI prints.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(
    ...     simulation=SimulationSettings(duration=0.5))
    >>> fig = plot_comparison(compare(s, ["pfc", "rpfc"]))
    >>> sum("Omega" in ax.get_ylabel() for ax in fig.axes)  # all four rotors
    4
    """
    fig = Figure(figsize=(15, 10), layout="constrained")
    grid = fig.subplots(3, 4)
    series: list[tuple[Axes, str, Any]] = []
    for i, name in enumerate(("x, m", "y, m", "z (NED, down), m")):
        series.append((grid[0, i], name, lambda r, i=i: r.position[:, i]))
    for i, name in enumerate((r"$\Phi$, deg", r"$\Theta$, deg", r"$\Psi$, deg")):
        series.append((grid[1, i], name, lambda r, i=i: np.degrees(r.attitude[:, i])))
    for i in range(4):
        series.append((grid[2, i], rf"$\Omega_{i + 1}$, rad/s", lambda r, i=i: r.rotor_speed[:, i]))
    first = next(iter(cmp.results.values()))
    for ax, label, get in series:
        for kind, r in cmp.results.items():
            y = get(r)
            color = COLORS.get(kind, "k")
            ax.plot(r.t, y, color=color, lw=1.0, label=kind.upper())
            if not r.flown and r.t.size:
                ax.plot([r.t[-1]], [y[-1]], "x", color=color, ms=7)
        ax.set_ylabel(label)
        ax.set_xlabel("time, s")
        ax.grid(True, alpha=0.3)
    for i in range(3):
        grid[0, i].plot(first.t, first.position_command[:, i], "k--", lw=0.8, label="command")
    kinds = list(cmp.metrics)
    tv = [cmp.metrics[k]["chattering"]["rotor"] for k in kinds]
    bar = grid[0, 3]
    bar.barh([k.upper() for k in kinds], tv, color=[COLORS.get(k, "k") for k in kinds])
    bar.set_xscale("log")
    bar.invert_yaxis()
    bar.set_xlabel("rotor command TV, rad/s^2")
    bar.set_title("chattering index", loc="left")
    key = grid[1, 3]
    key.axis("off")
    handles, labels = grid[0, 0].get_legend_handles_labels()
    for kind, r in cmp.results.items():
        if not r.flown:
            handles.append(Line2D([], [], color=COLORS.get(kind, "k"), marker="x", ls=""))
            labels.append(f"{kind.upper()} {stop_label(r)}")
    key.legend(handles, labels, loc="center", fontsize=9, title="controllers")
    fig.suptitle(f"{cmp.scenario.name}: controllers compared", parse_math=False)  # a name, not TeX
    return fig


def comparison_rows(cmp: Comparison) -> tuple[list[str], list[list[str]]]:
    """The comparison table's header and rows (value, and the ratio to RPFC in brackets
    when RPFC was flown: :func:`ratio_caption`),
    the one source of the Markdown, the HTML and the terminal table; each metric's row
    label carries its unit (``TV rotor, rad/s^2``: total variation per second)."""
    kinds = list(cmp.metrics)
    head = ["metric", *[k.upper() for k in kinds]]
    rows: list[list[str]] = []
    m = cmp.metrics
    rows.append(["status", *[m[k]["status"] for k in kinds]])
    for key in ("x", "y", "z", "phi", "theta", "psi"):
        rows.append([f"ISE {key}", *[_cell(m[k]["ise"][key], m[k], "ise", key) for k in kinds]])
    for key in ("omega1", "omega2", "omega3", "omega4"):
        rows.append([f"MSV {key}", *[f"{m[k]['msv'][key]:,.0f}" for k in kinds]])
    for key, unit in (("rotor", "rad/s^2"), ("force", "N/s"), ("moment", "N m/s")):
        rows.append(
            [
                f"TV {key}, {unit}",
                *[_cell(m[k]["chattering"][key], m[k], "chattering", key) for k in kinds],
            ]
        )
    rows.append(["step median, us", *[f"{m[k]['step_time_us']['median']:.1f}" for k in kinds]])
    rows.append(["step p99, us", *[f"{m[k]['step_time_us']['p99']:.1f}" for k in kinds]])
    return head, rows


def ratio_caption(cmp: Comparison) -> str:
    """What the table's cells hold: each value and, when RPFC was flown, its ratio to RPFC
    in brackets (the title of the terminal table, the Markdown and the page).

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=0.2))
    >>> ratio_caption(compare(s, ["pfc", "rpfc"])), ratio_caption(compare(s, ["pfc"]))
    ('value (ratio to RPFC)', 'value (no ratio: RPFC not flown)')
    """
    return "value (ratio to RPFC)" if "rpfc" in cmp.metrics else "value (no ratio: RPFC not flown)"


def comparison_markdown(cmp: Comparison) -> str:
    """The comparison table (:func:`comparison_rows`) as Markdown."""
    head, rows = comparison_rows(cmp)
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    note = (
        "value, and in brackets the ratio to RPFC"
        if "rpfc" in cmp.metrics
        else "values; no ratios: RPFC was not flown"
    )
    return "\n".join(out) + f"\n\n({note})\n"


def comparison_markdown_html(cmp: Comparison) -> Markup:
    """The comparison table (:func:`comparison_markdown`) as an HTML table; a failed
    flight's status is marked.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=0.5))
    >>> comparison_markdown_html(compare(s, ["pfc"])).startswith("<table")
    True
    """
    lines = [ln for ln in comparison_markdown(cmp).splitlines() if ln.startswith("|")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = []
    for ln in lines[2:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows.append(
            [
                {
                    "text": c,
                    "cls": "status-bad" if cells[0] == "status" and i > 0 and c != "ok" else "",
                    "right": i > 0,
                }
                for i, c in enumerate(cells)
            ]
        )
    return render("table.html.j2", cls="", head=head, rows=rows)


def _cell(v: float, entry: dict[str, Any], group: str, key: str) -> str:
    ratio = entry.get("ratio_to_rpfc")
    r = None if ratio is None else ratio[group][key]
    return f"{v:.4g}" + ("" if r is None else f" ({r:.3g}x)")


def write_comparison(cmp: Comparison, out_dir: str | Path) -> dict[str, Path]:
    """Write compare.json, compare.md, compare.png, each flight (``flights/KIND.npz``,
    ``.csv.gz`` and its units) and the interactive ``compare.html`` into ``out_dir``
    (``rpfc view out_dir`` rewrites the page from the saved flights)."""
    from rpfc.io import atomic_write_text, write_json
    from rpfc.report.pages import FLIGHTS_DIR, save_flight_files, write_comparison_page
    from rpfc.report.plots import save_figure

    out = Path(out_dir)
    files = {
        "json": write_json(out / "compare.json", cmp.to_json()),
        "markdown": atomic_write_text(out / "compare.md", comparison_markdown(cmp)),
        "figure": save_figure(plot_comparison(cmp), out / "compare.png"),
    }
    links: list[tuple[str, Path]] = [(f"{k}: {p.name}", p) for k, p in files.items()]
    for kind, r in cmp.results.items():
        saved = save_flight_files(r, out / FLIGHTS_DIR, kind, ".csv.gz")
        files[f"flight_{kind}"] = next(path for _, path in saved if path.suffix == ".npz")
        links += saved
    files["page"] = write_comparison_page(
        cmp,
        out / "compare.html",
        table_html=comparison_markdown_html(cmp),
        table_caption=ratio_caption(cmp),
        data_files=links,
    )
    return files
