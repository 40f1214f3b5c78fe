"""Run one flight: the readable Python engine (SPEC.md §5-7).

Per sample k (the control period dt): the cascade computes rotor commands from the state
x(k) and the command zeta_c(k); the metrics record sample k; the plant is integrated
from k to k+1 with the rotor commands and the disturbance held (RK4 by default).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from rpfc.control.rpfc import RPFCDesign, RPFCState
from rpfc.errors import ScenarioError, SimulationError
from rpfc.quadrotor.cascade import flight_control_initial_state, flight_control_step
from rpfc.quadrotor.dynamics import INPUT_SIZE, STATE_SIZE, hover_state, quadrotor_derivative
from rpfc.quadrotor.integrators import INTEGRATORS
from rpfc.sim.result import LOOP_SIGNALS, FlightResult, FlightStatus
from rpfc.sim.scenario import Scenario, load_scenario

__all__ = ["ENGINES", "FlightLimits", "signals_of", "simulate"]

#: Engines: "auto" picks "compiled" wherever it supports the scenario, else "python".
ENGINES = ("auto", "compiled", "python")

#: |Theta| at which a flight stops: R_r(eta) is singular at 90 deg.
ATTITUDE_LIMIT = math.radians(85.0)
#: |zeta| (m) beyond which a flight is declared diverged.
POSITION_BOUND = 1.0e3


class FlightLimits:
    """Divergence limits: ``attitude`` (rad, |Theta|) and ``position`` (m, |zeta|)."""

    def __init__(self, attitude: float = ATTITUDE_LIMIT, position: float = POSITION_BOUND) -> None:
        self.attitude = attitude
        self.position = position


def signals_of(scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample times, position commands and the disturbance inputs of a scenario.

    Returns
    -------
    t : (K,)
    zeta_c : (K, 3)
    disturbance : (K, 9)
        Body force, body moment and inertial force per sample (``w[4:13]`` of the
        dynamics' input vector).
    """
    t = np.arange(scenario.simulation.samples, dtype=np.float64) * scenario.simulation.dt
    zeta_c = np.asarray(scenario.command.build()(t), dtype=np.float64)
    component = scenario.disturbance.build()
    F, M = (np.asarray(a, dtype=float) for a in component(t))
    for name, arr in (("command", zeta_c), ("disturbance force", F), ("disturbance moment", M)):
        if arr.shape != (t.size, 3):
            raise ScenarioError(f"{name} must give shape ({t.size}, 3), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ScenarioError(f"{name} has non-finite values")
    D = np.zeros((t.size, 9))
    D[:, 3:6] = M
    if getattr(component, "frame", "body") == "inertial":
        D[:, 6:9] = F
    else:
        D[:, 0:3] = F
    return t, zeta_c, D


def simulate(
    scenario: Scenario | dict[str, Any] | str,
    engine: str | None = None,
    *,
    limits: FlightLimits | None = None,
) -> FlightResult:
    """Fly one scenario and return its :class:`FlightResult`.

    Parameters
    ----------
    scenario : Scenario, dict or path
        Validated through :func:`~rpfc.load_scenario`.
    engine : {"auto", "compiled", "python"}, optional
        The simulator; default the scenario's ``simulation.engine`` ("auto": the
        compiled engine wherever it supports the scenario, else Python, with the reason
        in ``result.notes``). Both give the same record to within 1e-9.
    limits : FlightLimits, optional
        Divergence limits.

    Returns
    -------
    FlightResult
        ``status`` is "ok" or why the flight stopped; the record is kept up to there.

    Examples
    --------
    >>> import rpfc
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(
    ...     simulation=rpfc.sim.scenario.SimulationSettings(duration=1.0))
    >>> r = rpfc.simulate(s)
    >>> r.status.value, r.t.size
    ('ok', 101)
    """
    scenario = load_scenario(scenario)
    engine = scenario.simulation.engine if engine is None else engine
    if engine not in ENGINES:
        raise SimulationError(
            f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}"
        )
    lim = limits or FlightLimits()
    notes: list[str] = []
    if engine in ("auto", "compiled"):
        from rpfc.sim import compiled

        reason = compiled.unsupported_reason(scenario)
        if reason is None:
            return _from_compiled(scenario, compiled.fly_compiled(scenario, lim), lim)
        if engine == "compiled":
            raise SimulationError(f"the compiled engine cannot fly this scenario: {reason}")
        notes.append(f"fell back to the Python engine: {reason}")
    engine = "python"
    sim = scenario.simulation
    dt = sim.dt
    t, zeta_c, D = signals_of(scenario)
    K = t.size
    design = scenario.flight_controller()
    p = scenario.plant_vehicle.as_vector()
    integrate = INTEGRATORS[sim.integrator]

    X = np.empty((K, STATE_SIZE))
    eta_c = np.empty((K, 3))
    omega_c = np.empty((K, 4))
    f_u = np.empty((K, 3))
    M_c = np.empty((K, 3))
    loop_names = [name for name, d in (("translational", design.translational),
                                       ("rotational", design.rotational))
                  if isinstance(d, RPFCDesign)]
    loops = {name: {s: np.empty((K, 3)) for s in LOOP_SIGNALS} for name in loop_names}

    x = hover_state(scenario.plant_vehicle)
    state = flight_control_initial_state(design, x)
    w = np.empty(INPUT_SIZE)
    status, status_step, message, clipped = FlightStatus.OK, None, "", 0
    recorded = K
    start = time.perf_counter()
    for k in range(K):
        out, state = flight_control_step(design, state, x, zeta_c[k])
        X[k] = x
        eta_c[k] = out.attitude_command
        omega_c[k] = out.rotor_command
        f_u[k] = out.force
        M_c[k] = out.moment
        clipped += out.clipped
        for name in loop_names:
            st = getattr(state, name)
            assert isinstance(st, RPFCState)
            rec = loops[name]
            rec["u0"][k], rec["u1"][k], rec["sigma"][k] = st.u0, st.u1, st.sigma
        if k == K - 1:
            break
        w[0:4] = out.rotor_command
        w[4:13] = D[k]
        x = integrate(quadrotor_derivative, x, w, p, dt)
        stop = _check(x, lim)
        if stop is not None:
            status, message = stop
            status_step, recorded = k + 1, k + 1
            break
    elapsed = time.perf_counter() - start
    n = recorded
    return FlightResult(
        scenario=scenario, t=t[:n], state=X[:n], position_command=zeta_c[:n],
        attitude_command=eta_c[:n], rotor_command=omega_c[:n], force=f_u[:n], moment=M_c[:n],
        loops={name: {s: a[:n] for s, a in sig.items()} for name, sig in loops.items()},
        status=status, status_step=status_step, message=message, clipped_steps=int(clipped),
        engine=engine, elapsed=elapsed, notes=notes,
    )


def _from_compiled(scenario: Scenario, out: dict[str, Any], lim: FlightLimits) -> FlightResult:
    status = FlightStatus(out["status"])
    is_t, is_r = out["rpfc"]
    loops: dict[str, dict[str, np.ndarray]] = {}
    for name, flag, rec in (("translational", is_t, out["RT"]), ("rotational", is_r, out["RR"])):
        if flag:
            loops[name] = {s: np.ascontiguousarray(rec[:, i, :])
                           for i, s in enumerate(LOOP_SIGNALS)}
    message = status_message(status, lim)
    return FlightResult(
        scenario=scenario, t=out["t"], state=out["X"], position_command=out["zeta_c"],
        attitude_command=out["eta_c"], rotor_command=out["omega_c"], force=out["f_u"],
        moment=out["M_c"], loops=loops, status=status, status_step=out["status_step"],
        message=message, clipped_steps=out["clipped"], engine="compiled",
        elapsed=out["elapsed"],
    )


def _check(x: np.ndarray, lim: FlightLimits) -> tuple[FlightStatus, str] | None:
    if not np.all(np.isfinite(x)):
        status = FlightStatus.NON_FINITE
    elif abs(x[7]) >= lim.attitude:
        status = FlightStatus.ATTITUDE_SINGULAR
    elif math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2) > lim.position:
        status = FlightStatus.POSITION_DIVERGED
    else:
        return None
    return status, status_message(status, lim)


def status_message(status: FlightStatus, lim: FlightLimits) -> str:
    """The one-line reason for a status (the same from both engines)."""
    return {
        FlightStatus.OK: "",
        FlightStatus.NON_FINITE: "the state became non-finite",
        FlightStatus.ATTITUDE_SINGULAR: f"|Theta| reached {math.degrees(lim.attitude):.0f} deg "
        "(R_r is singular at 90 deg)",
        FlightStatus.POSITION_DIVERGED: f"|zeta| exceeded {lim.position:g} m",
    }[status]
