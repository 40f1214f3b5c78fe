"""Run one flight: the readable Python engine (docs/equations.md).

Per sample k (the control period dt): the cascade computes rotor commands from the state
x(k) and the command zeta_c(k); the metrics record sample k; the plant is integrated
from k to k+1 with the rotor commands and the disturbance held (RK4 by default).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from rpfc.errors import SimulationError
from rpfc.quadrotor.cascade import flight_control_initial_state, flight_control_step
from rpfc.quadrotor.dynamics import INPUT_SIZE, STATE_SIZE, hover_state
from rpfc.quadrotor.integrators import INTEGRATORS_INTO
from rpfc.sim import compiled
from rpfc.sim.conditions import LimitsSpec
from rpfc.sim.harness import actuate_into, command_queue, status_code, tilt_count_after
from rpfc.sim.kinds import ENGINE_NAMES
from rpfc.sim.layout import (
    LOOP_NAMES,
    OPT_OMEGA_MAX,
    OPT_OMEGA_MIN,
    RECORD_SLICES,
    RECORD_WIDTH,
    loop_columns,
    record_arrays,
)
from rpfc.sim.result import FlightResult, FlightStatus, status_message
from rpfc.sim.scenario import Scenario, load_scenario
from rpfc.sim.signals import measurement_noise, plant_options, signals_of

__all__ = ["ENGINES", "FlightLimits", "signals_of", "simulate", "status_message"]

#: Engines: "auto" picks "compiled" wherever it supports the scenario, else "python".
ENGINES = ENGINE_NAMES

#: Failure limits (alias kept for callers): see :class:`rpfc.sim.conditions.LimitsSpec`.
FlightLimits = LimitsSpec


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
    """The readable engine: the inputs of one flight, its record, and the loop.

    The plant side of each sample (delay and saturation, integration, the checks) runs
    the same functions as the compiled kernel (:mod:`rpfc.sim.harness`,
    :func:`~rpfc.quadrotor.integrators.rk4_step_into`), as plain Python.
    """

    def __init__(self, scenario: Scenario, lim: LimitsSpec, time_steps: bool) -> None:
        self.scenario, self.lim = scenario, lim
        self.t, self.zeta_c, self.D = signals_of(scenario)
        self.noise = measurement_noise(scenario)
        self.opts = plant_options(scenario, lim)
        self.design = scenario.flight_controller()
        self.p = scenario.plant_vehicle.as_vector()
        self.integrate = INTEGRATORS_INTO[scenario.simulation.integrator]
        K = self.t.size
        self.record = np.zeros((K, RECORD_WIDTH))  # columns: rpfc.sim.layout.RECORD_COLUMNS
        self.times = np.empty(K) if time_steps else None
        self.sat = np.zeros(4)
        self.clipped = 0

    def _record(self, k: int, x: np.ndarray, out: Any, state: Any, loops: tuple[str, ...]) -> None:
        row, sl = self.record[k], RECORD_SLICES
        row[sl["state"]] = x
        row[sl["attitude_command"]] = out.attitude_command
        row[sl["rotor_command"]] = out.rotor_command
        row[sl["force"]] = out.force
        row[sl["moment"]] = out.moment
        self.clipped += out.clipped
        for name in loops:
            st = getattr(state, name)
            u0, u1, sigma = loop_columns(name)
            row[sl[u0]], row[sl[u1]], row[sl[sigma]] = st.u0, st.u1, st.sigma

    def run(self, notes: list[str]) -> FlightResult:
        """Fly; per sample: control, record, delay and saturate, integrate, check."""
        K, noise, opts = self.t.size, self.noise, self.opts
        dt = self.scenario.simulation.dt
        x = hover_state(self.scenario.plant_vehicle)
        state = flight_control_initial_state(self.design, x if noise is None else x + noise[0])
        loops = tuple(
            name
            for name in LOOP_NAMES  # RPFC and ISMC loops
            if getattr(self.design, name).records_sliding
        )
        queue = command_queue(opts, x)  # commands in flight (delay)
        omin, omax = opts[OPT_OMEGA_MIN], opts[OPT_OMEGA_MAX]
        w = np.empty(INPUT_SIZE)
        work = [np.empty(STATE_SIZE) for _ in range(5)]  # integrator stages
        status, status_step, n, tilt_count = FlightStatus.OK, None, K, 0
        start = time.perf_counter()
        for k in range(K):
            x_meas = x if noise is None else x + noise[k]
            t0 = time.perf_counter()
            out, state = flight_control_step(self.design, state, x_meas, self.zeta_c[k])
            if self.times is not None:
                self.times[k] = time.perf_counter() - t0
            self._record(k, x, out, state, loops)
            actuate_into(queue, k, out.rotor_command, omin, omax, self.sat, w)
            if k == K - 1:
                break
            w[4:13] = self.D[k]
            try:
                self.integrate(x, w, self.p, dt, *work)
            except (ValueError, OverflowError, ZeroDivisionError):  # math.cos(inf) and kin
                status, status_step, n = FlightStatus.NON_FINITE, k + 1, k + 1
                break
            tilt_count = tilt_count_after(x, opts, tilt_count)
            code = status_code(x, opts, tilt_count)
            if code != FlightStatus.OK.code:
                status, status_step, n = FlightStatus.from_code(code), k + 1, k + 1
                break
        elapsed = time.perf_counter() - start
        blocks, signals = record_arrays(self.record[:n], loops)
        return _result(
            self.scenario,
            self.t[:n],
            self.zeta_c[:n],
            blocks,
            signals,
            status,
            status_step,
            self.lim,
            clipped=int(self.clipped),
            engine="python",
            elapsed=elapsed,
            notes=notes,
            saturated=self.sat,
            samples=n,
            step_time={} if self.times is None else {"controller": self.times[:n]},
        )


def _result(
    scenario: Scenario,
    t: np.ndarray,
    zeta_c: np.ndarray,
    blocks: dict[str, np.ndarray],
    loops: dict[str, dict[str, np.ndarray]],
    status: FlightStatus,
    status_step: int | None,
    lim: LimitsSpec,
    *,
    clipped: int,
    engine: str,
    elapsed: float,
    notes: list[str],
    saturated: np.ndarray,
    samples: int,
    step_time: dict[str, np.ndarray],
) -> FlightResult:
    """The :class:`FlightResult` of either engine's record (named blocks)."""
    return FlightResult(
        scenario=scenario,
        t=t,
        position_command=zeta_c,
        state=blocks["state"],
        attitude_command=blocks["attitude_command"],
        rotor_command=blocks["rotor_command"],
        force=blocks["force"],
        moment=blocks["moment"],
        loops=loops,
        status=status,
        status_step=status_step,
        message=status_message(status, lim),
        clipped_steps=clipped,
        engine=engine,
        elapsed=elapsed,
        notes=notes,
        rotor_saturation=tuple(float(v) / samples for v in saturated),  # type: ignore[arg-type]
        step_time=step_time,
    )


def _from_compiled(
    scenario: Scenario, out: compiled.CompiledFlight, lim: LimitsSpec
) -> FlightResult:
    return _result(
        scenario,
        out.t,
        out.position_command,
        out.blocks,
        out.loops,
        out.status,
        out.status_step,
        lim,
        clipped=out.clipped,
        engine="compiled",
        elapsed=out.elapsed,
        notes=[],
        saturated=out.saturated,
        samples=max(1, out.t.size),
        step_time={},
    )
