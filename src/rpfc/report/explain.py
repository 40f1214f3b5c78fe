"""What the paper's RPFC runs must have done differently: the gap, decomposed.

The paper's RPFC position cells (Table 5) lie above the text's reading by an amount that is
the same in every condition (Masuda & Uchiyama, Drones 2025, 9(7), 506). This module
computes that table (paper minus ours per condition and output), sets the ``z`` excess
beside ``3 e_z(0)^2``, and scores a named diagnostic **run variant** piece by piece:

``"paper"``
    The text's reading (the default; the paper presets, unchanged).
``"rpfc-as-run"``
    For the RPFC runs only: the ISE sums count the first sample
    :data:`AS_RUN_EXTRA_SAMPLES` more times (``ISE_l + 3 e_l(0)^2``, as if three extra
    initial samples were summed), and the translational RPFC uses the time constant
    :data:`AS_RUN_TRANSLATIONAL_T` instead of Table 2's 0.2 s.
``"rpfc-as-run-samples"``, ``"rpfc-as-run-time-constant"``
    Each of those two pieces alone.

The variants are diagnostics of what the authors' code may have done, not readings of
the text; the PFC runs are never changed. Both pieces sit on the public API: the time
constant is a scenario replace, the extra samples are added to the sums from the
flight's record (:meth:`RunVariant.ise`). See docs/fidelity.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from rpfc.errors import ScenarioError
from rpfc.report.paper import PAPER_ISE, SMALL_CELL
from rpfc.report.templating import Markup, render
from rpfc.sim.loops import LoopSettings
from rpfc.sim.metrics import ISE_KEYS
from rpfc.sim.result import FlightResult
from rpfc.sim.runner import simulate
from rpfc.sim.scenario import Scenario, paper_scenario

if TYPE_CHECKING:
    from rich.console import RenderableType

__all__ = [
    "AS_RUN_EXTRA_SAMPLES",
    "AS_RUN_TRANSLATIONAL_T",
    "RUN_VARIANTS",
    "GapExplanation",
    "RunVariant",
    "explain_gap",
    "explain_html",
    "explain_markdown",
    "explain_rich",
    "run_variant",
]

#: Extra initial samples in the RPFC runs' ISE sums (``rpfc-as-run``).
AS_RUN_EXTRA_SAMPLES = 3
#: Translational time constant T of the RPFC runs, s (``rpfc-as-run``; Table 2: 0.2 s).
AS_RUN_TRANSLATIONAL_T = 0.2142
#: The position outputs the gap is about.
POSITION_KEYS = ("x", "y", "z")
LABELS = {"x": "x", "y": "y", "z": "z", "phi": "Φ", "theta": "Θ", "psi": "Ψ"}


@dataclass(frozen=True)
class RunVariant:
    """How the paper's runs are flown and summed (a diagnostic; RPFC runs only).

    Attributes
    ----------
    name : str
        The variant's name (a key of :data:`RUN_VARIANTS`).
    description : str
        One line on what it changes.
    extra_initial_samples : int
        The first sample counts this many extra times in the RPFC runs' ISE sums.
    translational_time_constant : float or None
        T of the RPFC runs' translational loop, s; None: Table 2's value.

    Examples
    --------
    >>> v = run_variant("rpfc-as-run")
    >>> v.extra_initial_samples, v.translational_time_constant, v.changes("pfc")
    (3, 0.2142, False)
    >>> v.scenario("rpfc", 2).controller.translational.time_constant
    0.2142
    >>> v.scenario("pfc", 2) == paper_scenario("pfc", 2)
    True
    """

    name: str
    description: str
    extra_initial_samples: int = 0
    translational_time_constant: float | None = None

    def __post_init__(self) -> None:
        n, T = self.extra_initial_samples, self.translational_time_constant
        if not isinstance(self.name, str) or not self.name:
            raise ScenarioError(f"RunVariant.name must be a non-empty string, got {self.name!r}")
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ScenarioError(
                f"RunVariant.extra_initial_samples must be an integer >= 0 (samples), got {n!r}"
            )
        if T is not None and (
            isinstance(T, bool) or not isinstance(T, (int, float)) or not math.isfinite(T) or T <= 0
        ):
            raise ScenarioError(
                "RunVariant.translational_time_constant must be a positive number (s) or "
                f"None, got {T!r}"
            )

    def changes(self, controller: str) -> bool:
        """Whether this variant changes the runs of ``controller`` (only RPFC's)."""
        return controller == "rpfc" and (
            self.extra_initial_samples > 0 or self.translational_time_constant is not None
        )

    def scenario(self, controller: str, condition: int) -> Scenario:
        """The paper scenario of one run under this variant."""
        s = paper_scenario(controller, condition)
        T = self.translational_time_constant
        if controller != "rpfc" or T is None:
            return s
        c = s.controller
        assert isinstance(c.translational, LoopSettings)  # a preset: a declared loop
        loop = replace(c.translational, time_constant=T)
        return s.replace(
            name=f"{s.name}-{self.name}",
            description=f"{s.description}; diagnostic variant {self.name}",
            controller=replace(c, translational=loop),
        )

    def ise(self, result: FlightResult) -> dict[str, float]:
        """The ISE of one run as this variant sums it: ``ISE_l + n e_l(0)^2`` for RPFC
        (``n`` = :attr:`extra_initial_samples`), the plain sums otherwise."""
        plain = result.ise
        n = self.extra_initial_samples
        if result.scenario.controller.kind != "rpfc" or n == 0 or result.t.size == 0:
            return plain
        e0 = initial_error(result)
        return {k: plain[k] + n * float(e0[i]) ** 2 for i, k in enumerate(ISE_KEYS)}


def initial_error(result: FlightResult) -> np.ndarray:
    """``e(0) = [zeta_c - zeta; eta_c - eta]`` at the first sample (m, rad), from the record."""
    return np.concatenate(
        [
            result.position_command[0] - result.position[0],
            result.attitude_command[0] - result.attitude[0],
        ]
    )


#: The named run variants of :func:`rpfc.report.reproduce.reproduce`.
RUN_VARIANTS: dict[str, RunVariant] = {
    v.name: v
    for v in (
        RunVariant("paper", "the text's reading (Tables 1-4 with the fitted readings)"),
        RunVariant(
            "rpfc-as-run",
            f"RPFC runs: {AS_RUN_EXTRA_SAMPLES} extra initial samples in the ISE sums and "
            f"translational T = {AS_RUN_TRANSLATIONAL_T:g} s",
            AS_RUN_EXTRA_SAMPLES,
            AS_RUN_TRANSLATIONAL_T,
        ),
        RunVariant(
            "rpfc-as-run-samples",
            f"RPFC runs: {AS_RUN_EXTRA_SAMPLES} extra initial samples in the ISE sums",
            extra_initial_samples=AS_RUN_EXTRA_SAMPLES,
        ),
        RunVariant(
            "rpfc-as-run-time-constant",
            f"RPFC runs: translational T = {AS_RUN_TRANSLATIONAL_T:g} s",
            translational_time_constant=AS_RUN_TRANSLATIONAL_T,
        ),
    )
}


def run_variant(variant: str | RunVariant) -> RunVariant:
    """The :class:`RunVariant` of a name (a :class:`RunVariant` is returned as it is).

    Raises
    ------
    ScenarioError
        For an unknown name: the message names the parameter and lists the choices.

    Examples
    --------
    >>> run_variant("paper").changes("rpfc")
    False
    >>> run_variant("as-run")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: variant must be one of 'paper', 'rpfc-as-run', ..., got 'as-run'
    """
    if isinstance(variant, RunVariant):
        return variant
    if not isinstance(variant, str) or variant not in RUN_VARIANTS:
        raise ScenarioError(
            f"variant must be one of {', '.join(map(repr, RUN_VARIANTS))}, got {variant!r}"
        )
    return RUN_VARIANTS[variant]


# ---------------------------------------------------------------- the decomposition
ISE = Mapping[str, float]


@dataclass(frozen=True)
class GapExplanation:
    """The RPFC cells of Table 5 under the text's reading and each piece of
    ``rpfc-as-run``, per condition (all ISE dicts keyed like ``FlightResult.ise``).

    Attributes
    ----------
    text, samples, time_constant, as_run : dict
        ``{condition: ise}`` of the RPFC runs: the text's reading, the extra-samples
        piece alone, the time-constant piece alone, both.
    pfc_text, pfc_as_run : dict
        ``{condition: ise}`` of the PFC runs under the text's reading and under
        ``rpfc-as-run`` (the same runs: the variant leaves PFC alone).
    initial_error : dict
        ``{condition: e(0)}`` of the RPFC runs, m and rad (x, y, z, Phi, Theta, Psi).
    extra_samples : int
        The samples piece's count (3).

    Examples
    --------
    >>> p = {c: dict(PAPER_ISE["rpfc"][c]) for c in (1, 2, 3)}
    >>> g = GapExplanation(p, p, p, p, p, p, {c: np.zeros(6) for c in p}, 3)
    >>> g.offset(2, "z"), g.spread("x")
    (0.0, 0.0)
    """

    text: Mapping[int, ISE]
    samples: Mapping[int, ISE]
    time_constant: Mapping[int, ISE]
    as_run: Mapping[int, ISE]
    pfc_text: Mapping[int, ISE]
    pfc_as_run: Mapping[int, ISE]
    initial_error: Mapping[int, np.ndarray]
    extra_samples: int = AS_RUN_EXTRA_SAMPLES

    @property
    def conditions(self) -> tuple[int, ...]:
        """The conditions present, in order."""
        return tuple(sorted(self.text))

    def offset(self, condition: int, key: str) -> float:
        """Paper minus ours (the text's reading) for one RPFC cell."""
        return PAPER_ISE["rpfc"][condition][key] - self.text[condition][key]

    def spread(self, key: str) -> float:
        """Largest minus smallest :meth:`offset` over the conditions."""
        v = [self.offset(c, key) for c in self.conditions]
        return max(v) - min(v)

    def predicted_excess(self, condition: int, index: int = 2) -> float:
        """``extra_samples * e_l(0)^2`` (default ``l = z``)."""
        return self.extra_samples * float(self.initial_error[condition][index]) ** 2

    def pfc_unchanged(self) -> bool:
        """True when every PFC cell is the same under the variant (bit for bit)."""
        return all(dict(self.pfc_text[c]) == dict(self.pfc_as_run[c]) for c in self.pfc_text)


def explain_gap(
    text_results: Mapping[tuple[str, int], FlightResult],
    *,
    engine: str = "auto",
    time_constant_results: Mapping[int, FlightResult] | None = None,
    on_flight: Callable[[str, int, FlightResult], None] | None = None,
) -> GapExplanation:
    """Decompose the RPFC gap from the six runs of the text's reading.

    Parameters
    ----------
    text_results : mapping
        ``{(controller, condition): FlightResult}`` of the text's reading
        (:func:`rpfc.report.reproduce.run_paper_flights`).
    engine : str
        Simulator of the extra flights.
    time_constant_results : mapping, optional
        ``{condition: FlightResult}`` of the RPFC runs with translational
        T = :data:`AS_RUN_TRANSLATIONAL_T`; flown (three flights) when omitted.
    on_flight : callable, optional
        Called as ``on_flight("rpfc", condition, result)`` after each extra flight.
    """
    both = RUN_VARIANTS["rpfc-as-run"]
    samples = RUN_VARIANTS["rpfc-as-run-samples"]
    conds = sorted(c for k, c in text_results if k == "rpfc")
    tc: dict[int, FlightResult] = dict(time_constant_results or {})
    for c in conds:
        if c not in tc:
            tc[c] = simulate(both.scenario("rpfc", c), engine=engine)
            if on_flight is not None:
                on_flight("rpfc", c, tc[c])
    rp = {c: text_results[("rpfc", c)] for c in conds}
    pf = {c: text_results[("pfc", c)] for c in sorted(c for k, c in text_results if k == "pfc")}
    return GapExplanation(
        text={c: r.ise for c, r in rp.items()},
        samples={c: samples.ise(r) for c, r in rp.items()},
        time_constant={c: tc[c].ise for c in conds},
        as_run={c: both.ise(tc[c]) for c in conds},
        pfc_text={c: r.ise for c, r in pf.items()},
        pfc_as_run={c: both.ise(r) for c, r in pf.items()},
        initial_error={c: initial_error(r) for c, r in rp.items()},
        extra_samples=both.extra_initial_samples,
    )


# ---------------------------------------------------------------- the tables as rows
def _pct(ours: float, paper: float) -> str:
    if paper < SMALL_CELL:  # printed 0.000-0.051: large rounding, absolute
        return f"{ours - paper:+.3f}"
    return f"{100 * (ours / paper - 1):+.2f}%"


def _tables(g: GapExplanation) -> list[tuple[str, list[str], list[list[str]], str]]:
    """(title, header, rows, footnote) of the three tables."""
    conds = g.conditions
    offsets = [
        [f"Condition {c}", *[f"{g.offset(c, k):+.3f}" for k in POSITION_KEYS]] for c in conds
    ]
    offsets.append(["spread (max - min)", *[f"{g.spread(k):.3f}" for k in POSITION_KEYS]])
    t1 = (
        "RPFC, paper minus rpfc (the text's reading), ISE",
        ["", *POSITION_KEYS],
        offsets,
        "The same in every condition: the disturbance rejection matches the paper and the "
        "nominal command response does not.",
    )
    z_rows = [
        [
            f"Condition {c}",
            f"{g.initial_error[c][2]:+.3f}",
            f"{g.offset(c, 'z'):+.3f}",
            f"{g.predicted_excess(c):.3f}",
            f"{100 * (g.offset(c, 'z') / g.predicted_excess(c) - 1):+.1f} %"
            if g.predicted_excess(c) > 0
            else "",
        ]
        for c in conds
    ]
    t2 = (
        f"z: the excess beside {g.extra_samples} x e_z(0)^2",
        ["", "e_z(0), m", "paper - rpfc", f"{g.extra_samples} e_z(0)^2", "difference"],
        z_rows,
        f"As if the paper's RPFC runs summed {g.extra_samples} extra initial samples of the "
        "climb (e_z(0) = z_c(0) - z(0)).",
    )
    rows = []
    for c in conds:
        for k in ISE_KEYS:
            p = PAPER_ISE["rpfc"][c][k]
            row = [str(c), LABELS[k], f"{p:.3f}"]
            for src in (g.text, g.samples, g.time_constant, g.as_run):
                v = src[c][k]
                row.append(f"{v:.3f} {_pct(v, p)}")
            rows.append(row)
    pfc_note = (
        "PFC cells: unchanged by the variant (bit-identical runs)."
        if g.pfc_unchanged()
        else "PFC cells: CHANGED by the variant."
    )
    t3 = (
        "RPFC cells under the diagnostic variant rpfc-as-run, piece by piece "
        "(value and difference from the paper: relative, absolute for cells printed below 0.1)",
        [
            "Condition",
            "Output",
            "paper",
            "text's reading",
            f"+{g.extra_samples} samples",
            f"T = {AS_RUN_TRANSLATIONAL_T:g} s",
            "rpfc-as-run (both)",
        ],
        rows,
        f"{pfc_note} Largest position difference under rpfc-as-run: "
        f"{100 * worst_position(g.as_run):.2f} %.",
    )
    contrib = []
    for c in conds:
        for k in POSITION_KEYS:
            base = g.text[c][k]
            contrib.append(
                [
                    str(c),
                    LABELS[k],
                    f"{g.offset(c, k):+.3f}",
                    f"{g.samples[c][k] - base:+.3f}",
                    f"{g.time_constant[c][k] - base:+.3f}",
                    f"{g.as_run[c][k] - base:+.3f}",
                    f"{PAPER_ISE['rpfc'][c][k] - g.as_run[c][k]:+.3f}",
                ]
            )
    t4 = (
        "Contribution of each piece to the RPFC position cells (ISE added to the text's reading)",
        [
            "Condition",
            "Output",
            "paper - rpfc",
            f"+{g.extra_samples} samples",
            f"T = {AS_RUN_TRANSLATIONAL_T:g} s",
            "both",
            "paper - both",
        ],
        contrib,
        "The samples piece moves z only (e(0) is zero in x and y); the T piece moves x and "
        "y, and z a little.",
    )
    return [t1, t2, t4, t3]


def worst_position(ise: Mapping[int, ISE]) -> float:
    """The largest ``|ours / paper - 1|`` of the RPFC position cells in ``ise``."""
    return max(abs(ise[c][k] / PAPER_ISE["rpfc"][c][k] - 1) for c in ise for k in POSITION_KEYS)


INTRO = (
    "The paper's RPFC position cells lie above the text's reading by an amount that is the "
    "same in every condition. Two pieces, neither described in the text, account for it: "
    "in z, three extra initial samples in the ISE sums; in x and y, a slightly slower "
    "nominal response (translational T = {T:g} s instead of 0.2 s). Together they form the "
    "diagnostic variant rpfc-as-run (RPFC runs only; the default stays the text's reading). "
    "The attitude cells stay unexplained."
)


def _label_columns(head: list[str]) -> int:
    """How many leading columns are labels (left-aligned), not numbers."""
    return 2 if head[:2] == ["Condition", "Output"] else 1


def explain_markdown(g: GapExplanation) -> str:
    """The decomposition as Markdown (``explain.md`` of ``rpfc reproduce --explain``)."""
    out = ["# The RPFC gap, decomposed", "", INTRO.format(T=AS_RUN_TRANSLATIONAL_T), ""]
    for title, head, rows, foot in _tables(g):
        out += [f"## {title}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(r) + " |" for r in rows]
        out += ["", foot, ""]
    return "\n".join(out)


def explain_html(g: GapExplanation) -> Markup:
    """The decomposition as an HTML fragment for the report (the template escapes every
    text)."""
    tables = []
    for title, head, rows, foot in _tables(g):
        labels = _label_columns(head)
        cells = [[{"text": v, "right": i >= labels} for i, v in enumerate(r)] for r in rows]
        tables.append(
            {
                "title": title,
                "table": render("table.html.j2", cls="explain", head=head, rows=cells),
                "foot": foot,
            }
        )
    return render("explain.html.j2", intro=INTRO.format(T=AS_RUN_TRANSLATIONAL_T), tables=tables)


def explain_rich(g: GapExplanation) -> list[RenderableType]:
    """The decomposition as rich renderables for the terminal (plain text, never markup)."""
    from rich.table import Table
    from rich.text import Text

    out: list[RenderableType] = [Text(INTRO.format(T=AS_RUN_TRANSLATIONAL_T))]
    for title, head, rows, foot in _tables(g):
        t = Table(title=Text(title), title_justify="left", caption=Text(foot))
        for i, h in enumerate(head):
            t.add_column(Text(h), justify="left" if i < _label_columns(head) else "right")
        for r in rows:
            t.add_row(*[Text(v) for v in r])
        out.append(t)
    return out
