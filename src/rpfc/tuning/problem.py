"""What one trial evaluates: a design file's linear analysis or a Monte Carlo of flights.

:class:`TuneProblem` is plain data (it crosses to worker processes and Dask workers);
:func:`evaluate` turns a trial's knob values into every goal of the problem.

Linear goals (the design file's ``[simulation]`` step command and step disturbance,
:func:`rpfc.analysis.simulate_linear`; worst channel): the setpoint response's
``settling_time`` (2 %, s; the duration when not settled), ``overshoot`` and
``undershoot`` (%), ``rise_time`` (s), measured without the disturbance; ``ise`` and
``effort`` (summed over the channels) and ``peak_input`` (``max |u|``) of the whole run;
``spectral_radius`` and ``dominant_time_constant`` (s) of the closed loop
(:func:`rpfc.control.stability.closed_loop`), and the margins
(:func:`rpfc.analysis.robustness`), smallest over the channels: ``disk_margin``,
``gain_margin`` (dB: the nearer to instability of the upper margin and the lower one,
``min(GM_up, -GM_low)``; ``inf`` when no gain destabilises the loop), ``phase_margin``
(degrees) and ``delay_margin`` (s). A loop that is not STABLE has the worst value of every
goal but ``spectral_radius``.

With ``[mismatch]`` each goal is computed on every drawn true plant and the goals are
statistics over the draws (:mod:`rpfc.tuning.mismatch`).

Flight goals (:func:`rpfc.campaign.compute_chunk`: the compiled engine, one batch of
``[flights] draws`` vehicles, the same draws every trial): ``median_ise`` and ``p95_ise``
of the position ISE ``ise_x + ise_y + ise_z`` (or the attitude ISE) over the flights that
finished, ``failed_share`` (flights that did not finish, 0-1) and ``median_max_tilt``
(degrees).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rpfc.errors import RpfcError
from rpfc.tuning.space import LoopBase, loop_values

if TYPE_CHECKING:
    from rpfc.linear import DiscreteModel

__all__ = ["TuneProblem", "evaluate", "flight_goals"]

#: A failed or unsettled goal is reported as this (an infeasible, dominated value).
WORST = math.inf
#: The bound of an input channel left free by ``max_downward_force``, N.
UNBOUNDED = 1e6


@dataclass(frozen=True)
class TuneProblem:
    """Everything a worker needs to evaluate one trial (picklable).

    Attributes
    ----------
    kind : str
        "linear" (a design file) or "flights" (a scenario).
    target : dict
        The parsed design file (linear), or a scenario file path or preset name (flights).
    bases : dict
        :class:`~rpfc.tuning.space.LoopBase` per loop name ("" for a design file).
    dt : float
        Sampling time, s.
    random : dict
        Flights: parameter -> distribution table (``{"uniform": [lo, hi]}``).
    draws : int
        Flights: vehicles per trial.
    seed : int
        Flights: the campaign seed.
    metric : str
        Flights: "position" or "attitude".
    weight : float
        Flights: the controller's vehicle weight M g, N (``max_downward_force``).
    goals : tuple of str
        The goals the tune uses (the margins are computed only when one is asked for;
        empty: every goal).
    mismatch : dict or None
        Design target: ``[mismatch]`` as plain data (``factors`` or ``plants``, ``draws``,
        ``seed``, ``quantile``); None: the design model is the true plant.
    """

    kind: str
    target: dict[str, Any] | str
    bases: dict[str, LoopBase]
    dt: float
    random: dict[str, Any] = field(default_factory=dict)
    draws: int = 1
    seed: int = 0
    weight: float = 0.0
    goals: tuple[str, ...] = ()
    metric: str = "position"
    mismatch: dict[str, Any] | None = None


def _sliding_matrix(tau: float, rows: int) -> list[list[float]]:
    """S = [I, tau I] of a position-velocity loop (rows x 2 rows)."""
    return [
        [1.0 if j == i else 0.0 for j in range(rows)]
        + [tau if j == i else 0.0 for j in range(rows)]
        for i in range(rows)
    ]


def design_dict(problem: TuneProblem, values: dict[str, float]) -> dict[str, Any]:
    """The design file dictionary of a trial (linear problem)."""
    assert isinstance(problem.target, dict)  # a linear problem's: its design dictionary
    data = copy.deepcopy(problem.target)
    ctrl = data["controller"]
    new = loop_values(problem.bases[""], values)
    tau = new.pop("sliding_time_constant", None)
    new.pop("max_downward_force", None)  # refused for a design file by knobs_of
    if "coincidence_points" in new:
        ctrl.pop("coincidence_times", None)
    if "sigma_coincidence_points" in new:
        ctrl.pop("sigma_coincidence_times", None)
    ctrl.update(new)
    if tau is not None:
        n, m = len(data["plant"]["A"]), len(data["plant"]["B"][0])
        ctrl["switching_matrix"] = {
            "method": "place",
            "poles": sliding_poles(tau, n, m, problem.dt),
        }
    return data


def sliding_poles(tau: float, n: int, m: int, dt: float) -> list[float]:
    """The ``n - m`` sliding poles of ``sliding_time_constant = tau``: ``exp(-dt / tau_k)``
    with ``tau_k = tau / (1 + 0.5 (k // m))``, so that no pole repeats more than ``m``
    times (pole placement on the ``(n - m)``-state reduced system with ``m`` inputs cannot
    place a pole of higher multiplicity).

    Examples
    --------
    >>> [round(p, 6) for p in sliding_poles(1.0, 4, 1, 0.1)]
    [0.904837, 0.860708, 0.818731]
    >>> len(set(sliding_poles(1.0, 4, 2, 0.1)))
    1
    """
    return [float(np.exp(-dt * (1.0 + 0.5 * (k // m)) / tau)) for k in range(n - m)]


def scenario_parameters(problem: TuneProblem, values: dict[str, float]) -> dict[str, Any]:
    """The dotted scenario keys of a trial (flights problem)."""
    out: dict[str, Any] = {}
    for loop, base in problem.bases.items():
        new = loop_values(base, values, prefix=f"{loop}.")
        tau = new.pop("sliding_time_constant", None)
        if tau is not None:
            new["switching_matrix"] = _sliding_matrix(tau, 3)
        pull = new.pop("max_downward_force", None)
        if pull is not None:  # |f_x|, |f_y| and the upward f_z stay free
            new["input_limits"] = [[-UNBOUNDED] * 3, [UNBOUNDED, UNBOUNDED, pull * problem.weight]]
            new["anti_windup"] = "applied"
        out.update({f"controller.{loop}.{k}": v for k, v in new.items()})
    return out


_MARGINS = ("disk_margin", "gain_margin", "phase_margin", "delay_margin")
_RUN_GOALS = ("settling_time", "overshoot", "undershoot", "rise_time", "ise", "effort",
              "peak_input")  # fmt: skip


def linear_goals(
    data: dict[str, Any], wanted: tuple[str, ...] = (), plant: DiscreteModel | None = None
) -> dict[str, float]:
    """Every linear goal (module docstring) of a design dictionary on ``plant`` (default
    the design model); ``failed`` is 1.0 when the loop is not STABLE or its run not ok."""
    from rpfc.analysis import robustness
    from rpfc.control.stability import closed_loop
    from rpfc.designfile import controller_from_dict, simulation_of

    controller = controller_from_dict(data)
    rep = closed_loop(controller, plant)
    goals: dict[str, float] = {"spectral_radius": rep.spectral_radius}
    diag = rep.diagnostics
    goals["dominant_time_constant"] = diag.dominant_time_constant if diag else WORST
    result = simulation_of(data, controller, plant=plant) if "simulation" in data else None
    ok = rep.stable and (result is None or result.status == "ok")
    goals["failed"] = 0.0 if ok else 1.0
    if result is not None and ok:
        duration = float(result.t[-1])
        ms = result.metrics
        goals["settling_time"] = max(
            duration if s.settling_time is None else s.settling_time for s in ms
        )
        goals["overshoot"] = max(0.0 if s.overshoot is None else s.overshoot for s in ms)
        goals["undershoot"] = max(0.0 if s.undershoot is None else s.undershoot for s in ms)
        goals["rise_time"] = max(duration if s.rise_time is None else s.rise_time for s in ms)
        goals["ise"] = float(sum(s.ise for s in ms))
        goals["effort"] = float(sum(s.control_effort for s in ms))
        goals["peak_input"] = float(max(s.peak_input for s in ms))
    else:
        goals.update(dict.fromkeys(_RUN_GOALS, WORST))
    if wanted and not any(w.endswith(_MARGINS) for w in wanted):
        return goals
    if rep.stable:
        margins = robustness(controller, plant)
        ch = margins.channels
        goals["disk_margin"] = float(margins.disk_margin)
        goals["gain_margin"] = float(
            min(min(c.upper_gain_margin_db, -c.lower_gain_margin_db) for c in ch)
        )
        goals["phase_margin"] = float(min(abs(c.phase_margin) for c in ch))
        goals["delay_margin"] = float(min(c.delay_margin for c in ch))
    else:
        goals.update(disk_margin=0.0, gain_margin=-WORST, phase_margin=-WORST,
                     delay_margin=-WORST)  # fmt: skip
    return goals


def _linear_goals(problem: TuneProblem, data: dict[str, Any]) -> dict[str, float]:
    if problem.mismatch is None:
        goals = linear_goals(data, problem.goals)
        goals.pop("failed", None)
        return goals
    return mismatch_goals(problem, data, problem.mismatch["draws"], problem.mismatch["seed"])


def mismatch_goals(
    problem: TuneProblem, data: dict[str, Any], draws: int, seed: int
) -> dict[str, float]:
    """The goals over ``draws`` true plants of ``problem.mismatch`` from ``seed``."""
    from rpfc.tuning.mismatch import draw_plants, robust_goals

    spec = problem.mismatch or {}
    wanted = tuple(g.split("_", 1)[1] if g != "failed_share" else g for g in problem.goals)
    plants = draw_plants(data["plant"], spec, draws, seed)
    per = [linear_goals(data, wanted, p) for p in plants]
    return robust_goals(per, float(spec.get("quantile", 0.95)))


def flight_goals(rows: list[dict[str, Any]], metric: str = "position") -> dict[str, float]:
    """The flight goals of a campaign's rows (:func:`rpfc.campaign.compute_chunk`).

    Examples
    --------
    >>> rows = [{"status": "ok", "ise_x": 1.0, "ise_y": 1.0, "ise_z": 1.0, "max_tilt_deg": 2.0},
    ...         {"status": "position_diverged", "ise_x": 9e9, "ise_y": 0, "ise_z": 0,
    ...          "max_tilt_deg": 90.0}]
    >>> g = flight_goals(rows)
    >>> g["median_ise"], g["failed_share"], g["median_max_tilt"]
    (3.0, 0.5, 2.0)
    """
    axes = ("x", "y", "z") if metric == "position" else ("phi", "theta", "psi")
    ok = [r for r in rows if r["status"] == "ok"]
    share = 1.0 - len(ok) / len(rows) if rows else 1.0
    if not ok:
        return {"median_ise": WORST, "p95_ise": WORST, "failed_share": share,
                "median_max_tilt": WORST}  # fmt: skip
    ise = np.array([sum(r[f"ise_{a}"] for a in axes) for r in ok])
    return {
        "median_ise": float(np.median(ise)),
        "p95_ise": float(np.percentile(ise, 95)),
        "failed_share": share,
        "median_max_tilt": float(np.median([r["max_tilt_deg"] for r in ok])),
    }


def fly(
    problem: TuneProblem, parameters: dict[str, Any], draws: int, seed: int
) -> list[dict[str, Any]]:
    """The rows of a Monte Carlo of the scenario with ``parameters`` (one process, one
    numba thread): ``draws`` vehicles from ``seed``, as a campaign file with
    ``seed`` and ``[random]`` draws them (draw j is the same whatever ``draws``)."""
    from rpfc.campaign import CampaignSpec, compute_chunk
    from rpfc.sim.scenario import load_scenario

    spec = CampaignSpec(
        name="tune-trial",
        base=load_scenario(problem.target),
        seed=seed,
        grid={k: [v] for k, v in parameters.items()},
        random=problem.random,
        draws=draws,
    )
    return compute_chunk(spec, spec.runs(), threads=1)


def evaluate(problem: TuneProblem, values: dict[str, float]) -> dict[str, float]:
    """Every goal of ``problem`` for a trial's knob values; a design the package refuses
    (a singular basis, an unstable gamma) raises its :class:`~rpfc.errors.RpfcError`."""
    if problem.kind == "linear":
        return _linear_goals(problem, design_dict(problem, values))
    rows = fly(problem, scenario_parameters(problem, values), problem.draws, problem.seed)
    return flight_goals(rows, problem.metric)


def safe_evaluate(problem: TuneProblem, values: dict[str, float]) -> dict[str, Any]:
    """:func:`evaluate`, with a refused design as ``{"error": message}`` (never raises)."""
    try:
        return evaluate(problem, values)
    except RpfcError as exc:
        return {"error": str(exc)}
