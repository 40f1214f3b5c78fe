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

from rpfc.errors import ScenarioError, SimulationError
from rpfc.quadrotor.cascade import flight_control_initial_state, flight_control_step
from rpfc.quadrotor.dynamics import INPUT_SIZE, STATE_SIZE, hover_state, quadrotor_derivative
from rpfc.quadrotor.integrators import INTEGRATORS
from rpfc.sim.conditions import LimitsSpec
from rpfc.sim.result import LOOP_SIGNALS, FlightResult, FlightStatus
from rpfc.sim.scenario import Scenario, load_scenario

__all__ = ["ENGINES", "FlightLimits", "signals_of", "simulate"]

#: Engines: "auto" picks "compiled" wherever it supports the scenario, else "python".
ENGINES = ("auto", "compiled", "python")

#: Failure limits (alias kept for callers): see :class:`rpfc.sim.conditions.LimitsSpec`.
FlightLimits = LimitsSpec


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
    if scenario.wind.active:
        D[:, 6:9] += scenario.wind.force(t, scenario.simulation.dt)
    return t, zeta_c, D


def plant_options(scenario: Scenario, limits: LimitsSpec) -> np.ndarray:
    """[omega_min, omega_max, delay steps, tilt (rad), tilt steps, position (m),
    attitude singular (rad)] — the plant-side settings both engines use."""
    a = scenario.actuators
    return np.concatenate([[a.omega_min, a.omega_max, a.delay_steps(scenario.simulation.dt)],
                           limits.vector(scenario.simulation.dt)])


def measurement_noise(scenario: Scenario) -> np.ndarray | None:
    """(K, 16) noise on the state fed to the controllers, or None."""
    if not scenario.sensors.active:
        return None
    return scenario.sensors.noise(scenario.simulation.samples)


def simulate(
    scenario: Scenario | dict[str, Any] | str,
    engine: str | None = None,
    *,
    limits: LimitsSpec | None = None,
    time_steps: bool = False,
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
    limits : LimitsSpec, optional
        Failure limits; default the scenario's ``[limits]``.
    time_steps : bool, optional
        Record each loop's controller compute time per step (Python engine).

    Returns
    -------
    FlightResult
        ``status`` is "ok" or why the flight stopped; the record is kept up to there.

    Examples
    --------
    >>> import rpfc
    >>> from rpfc.sim.scenario import SimulationSettings
    >>> s = rpfc.paper_scenario("rpfc", 2).replace(
    ...     simulation=SimulationSettings(duration=1.0))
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
    lim = limits or scenario.limits
    notes: list[str] = []
    if engine in ("auto", "compiled") and not time_steps:
        from rpfc.sim import compiled

        reason = compiled.unsupported_reason(scenario)
        if reason is None:
            return _from_compiled(scenario, compiled.fly_compiled(scenario, lim), lim)
        if engine == "compiled":
            raise SimulationError(f"the compiled engine cannot fly this scenario: {reason}")
        notes.append(f"fell back to the Python engine: {reason}")
    elif engine == "compiled":
        raise SimulationError("time_steps=True needs the Python engine")
    flight = _PythonFlight(scenario, lim, time_steps)
    with np.errstate(all="ignore"):  # a diverging flight is reported by its status
        return flight.run(notes)


class _PythonFlight:
    """The readable engine: the inputs of one flight, its record, and the loop."""

    def __init__(self, scenario: Scenario, lim: LimitsSpec, time_steps: bool) -> None:
        self.scenario, self.lim = scenario, lim
        self.t, self.zeta_c, self.D = signals_of(scenario)
        self.noise = measurement_noise(scenario)
        self.opts = plant_options(scenario, lim)
        self.design = scenario.flight_controller()
        self.p = scenario.plant_vehicle.as_vector()
        self.integrate = INTEGRATORS[scenario.simulation.integrator]
        K = self.t.size
        self.X = np.empty((K, STATE_SIZE))
        self.eta_c = np.empty((K, 3))
        self.omega_c = np.empty((K, 4))
        self.f_u = np.empty((K, 3))
        self.M_c = np.empty((K, 3))
        self.times = np.empty(K) if time_steps else None
        self.sat = np.zeros(4)
        self.clipped = 0

    def _record(self, k: int, x: np.ndarray, out: Any, state: Any,
                loops: dict[str, dict[str, np.ndarray]]) -> None:
        self.X[k] = x
        self.eta_c[k] = out.attitude_command
        self.omega_c[k] = out.rotor_command
        self.f_u[k] = out.force
        self.M_c[k] = out.moment
        self.clipped += out.clipped
        for name, rec in loops.items():
            st = getattr(state, name)
            rec["u0"][k], rec["u1"][k], rec["sigma"][k] = st.u0, st.u1, st.sigma

    def _apply(self, command: np.ndarray, w: np.ndarray) -> None:
        """The plant saturates the (delayed) rotor command into ``w[0:4]``."""
        omin, omax = self.opts[0], self.opts[1]
        for i in range(4):
            a = command[i]
            if a < omin:
                a, self.sat[i] = omin, self.sat[i] + 1
            elif a > omax:
                a, self.sat[i] = omax, self.sat[i] + 1
            w[i] = a

    def run(self, notes: list[str]) -> FlightResult:
        """Fly; per sample: control, record, delay and saturate, integrate, check."""
        K, noise, opts = self.t.size, self.noise, self.opts
        x = hover_state(self.scenario.plant_vehicle)
        state = flight_control_initial_state(self.design, x if noise is None else x + noise[0])
        loops = {name: {s: np.empty((K, 3)) for s in LOOP_SIGNALS}
                 for name in ("translational", "rotational")
                 if getattr(self.design, name).records_sliding}  # RPFC and ISMC loops
        queue = [x[12:16].copy() for _ in range(int(opts[2]))]  # commands in flight (delay)
        w = np.empty(INPUT_SIZE)
        status, status_step, n, tilt_count = FlightStatus.OK, None, K, 0
        start = time.perf_counter()
        for k in range(K):
            x_meas = x if noise is None else x + noise[k]
            t0 = time.perf_counter()
            out, state = flight_control_step(self.design, state, x_meas, self.zeta_c[k])
            if self.times is not None:
                self.times[k] = time.perf_counter() - t0
            self._record(k, x, out, state, loops)
            queue.append(out.rotor_command)
            self._apply(queue.pop(0), w)
            if k == K - 1:
                break
            w[4:13] = self.D[k]
            try:
                x = self.integrate(quadrotor_derivative, x, w, self.p, self.scenario.simulation.dt)
            except (ValueError, OverflowError, ZeroDivisionError):  # math.cos(inf) and kin
                status, status_step, n = FlightStatus.NON_FINITE, k + 1, k + 1
                break
            tilt_count = tilt_count + 1 if max(abs(x[6]), abs(x[7])) > opts[3] else 0
            stop = _check(x, opts, tilt_count)
            if stop is not None:
                status, status_step, n = stop, k + 1, k + 1
                break
        elapsed = time.perf_counter() - start
        return FlightResult(
            scenario=self.scenario, t=self.t[:n], state=self.X[:n],
            position_command=self.zeta_c[:n], attitude_command=self.eta_c[:n],
            rotor_command=self.omega_c[:n], force=self.f_u[:n], moment=self.M_c[:n],
            loops={name: {s: a[:n] for s, a in sig.items()} for name, sig in loops.items()},
            status=status, status_step=status_step, message=status_message(status, self.lim),
            clipped_steps=int(self.clipped), engine="python", elapsed=elapsed, notes=notes,
            rotor_saturation=tuple(float(v) / n for v in self.sat),  # type: ignore[arg-type]
            step_time={} if self.times is None else {"controller": self.times[:n]},
        )


def _from_compiled(scenario: Scenario, out: dict[str, Any], lim: LimitsSpec) -> FlightResult:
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
        rotor_saturation=tuple(float(v) / max(1, out["t"].size) for v in out["sat"]),
    )


def _check(x: np.ndarray, opts: np.ndarray, tilt_count: int) -> FlightStatus | None:
    if not np.all(np.isfinite(x)):
        return FlightStatus.NON_FINITE
    if abs(x[7]) >= opts[6]:
        return FlightStatus.ATTITUDE_SINGULAR
    if tilt_count >= opts[4]:
        return FlightStatus.TILT_EXCEEDED
    if math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2) > opts[5]:
        return FlightStatus.POSITION_DIVERGED
    return None


def status_message(status: FlightStatus, lim: LimitsSpec) -> str:
    """The one-line reason for a status (the same from both engines)."""
    return {
        FlightStatus.OK: "",
        FlightStatus.NON_FINITE: "the state became non-finite",
        FlightStatus.ATTITUDE_SINGULAR: f"|Theta| reached {lim.attitude_singular:g} deg "
        "(R_r is singular at 90 deg)",
        FlightStatus.TILT_EXCEEDED: f"|roll| or |pitch| exceeded {lim.tilt:g} deg for "
        f"{lim.tilt_time:g} s",
        FlightStatus.POSITION_DIVERGED: f"|zeta| exceeded {lim.position:g} m",
    }[status]
