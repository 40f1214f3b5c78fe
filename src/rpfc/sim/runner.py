"""Run one flight: the readable Python engine (docs/equations.md).

Per sample k (the control period dt): the cascade computes rotor commands from the state
x(k) and the command zeta_c(k); the metrics record sample k; the plant is integrated
from k to k+1 with the rotor commands and the disturbance held (RK4 by default).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.errors import SimulationError
from rpfc.quadrotor.cascade import (
    FlightControllerState,
    flight_control_initial_state,
    flight_control_step,
)
from rpfc.quadrotor.dynamics import STATE_SIZE
from rpfc.sim import compiled, lockstep, sample
from rpfc.sim.conditions import LimitsSpec
from rpfc.sim.kinds import ENGINE_NAMES
from rpfc.sim.layout import (
    LOOP_NAMES,
    LOOP_START,
    MET_ISE,
    MET_MAX_TILT,
    MET_MSV,
    RECORD_WIDTH,
    WORK_START,
    finish_metrics,
    record_views,
)
from rpfc.sim.lockstep import python_block
from rpfc.sim.metrics import ISE_KEYS, MSV_KEYS, FlightMetrics
from rpfc.sim.packing import (
    PLANT_XFRAME,
    FlightExtras,
    RunInputs,
    RunOutputs,
    no_extras,
    pack_runs,
    run_outputs,
)
from rpfc.sim.result import FlightResult, FlightStatus, status_message
from rpfc.sim.sample_xframe import XFRAME_PLAIN
from rpfc.sim.sample_xframe import plain_parts as xframe_parts
from rpfc.sim.scenario import Scenario, load_scenario
from rpfc.sim.signals import measurement_noise, signals_of

__all__ = ["ENGINES", "FlightLimits", "signals_of", "simulate", "status_message"]

#: Engines: "auto" picks "compiled" wherever it supports the scenario, else "python".
ENGINES = ENGINE_NAMES

_X, _YC, _DK = WORK_START["x"], WORK_START["zeta_c"], WORK_START["d"]
_ETA, _OC = WORK_START["eta_c"], WORK_START["omega_c"]
_LT, _LR = WORK_START["translational"], WORK_START["rotational"]
_U, _U0, _U1, _SIG = (LOOP_START[n] for n in ("u", "u0", "u1", "sigma"))

#: Failure limits (alias kept for callers): see :class:`rpfc.sim.conditions.LimitsSpec`.
FlightLimits = LimitsSpec


def simulate(
    scenario: Scenario | dict[str, Any] | str | Path,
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
        ``elapsed`` is the flight alone: the first compiled flight of a process with an
        empty numba cache compiles the kernels first, reported apart in ``compile_s``
        (and a note).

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
            from rpfc._jit import compile_timer

            with compile_timer() as compiling:  # the first flight of a process compiles
                out = compiled.fly_compiled(scenario, lim)
            return _from_compiled(scenario, out, lim, compiling.seconds)
        if engine == "compiled":
            raise SimulationError(f"the compiled engine cannot fly this scenario: {reason}")
        notes.append(f"fell back to the Python engine: {reason}")
    elif engine == "compiled":
        raise SimulationError("time_steps=True needs the Python engine")
    flight = _PythonFlight(scenario, lim, time_steps)
    with np.errstate(all="ignore"):  # a diverging flight is reported by its status
        return flight.run(notes)


class _PythonFlight:
    """The readable engine: a block of one flight through the schedule every engine runs
    (:func:`~rpfc.sim.lockstep.python_block`), as plain Python.

    Its start, plant and checks are the parts of :mod:`rpfc.sim.sample` un-jitted (delay
    and saturation, the integrator stages, the checks; :mod:`rpfc.sim.harness`); its
    controls are the cascade of loop-law objects
    (:func:`~rpfc.quadrotor.cascade.flight_control_step`: any controller kind), whose
    outputs it writes into the flight's work row. A Crazyflie's (``vehicle.preset``):
    the parts of :mod:`rpfc.sim.sample_xframe` un-jitted, and its controls' thrust and
    moment through the "x" frame's mixer in place of the cascade's rotor command.
    """

    def __init__(self, scenario: Scenario, lim: LimitsSpec, time_steps: bool) -> None:
        self.scenario, self.lim = scenario, lim
        self.t, self.zeta_c, self.D = signals_of(scenario)
        self.noise = measurement_noise(scenario)
        self.design = scenario.flight_controller()
        self.inputs, _ = pack_runs([scenario], lim, strict=True, controls=False)
        # a Crazyflie (vehicle.preset): its plant and the "x" frame's mixer on the vehicle
        # the controller knows, the parts of rpfc.sim.sample_xframe un-jitted
        xframe = self.inputs.plant[0] == PLANT_XFRAME
        self.parts = xframe_parts() if xframe else sample.plain_parts()
        self.mixer = XFRAME_PLAIN["_mixer"] if xframe else None
        K = self.t.size
        self.times = np.empty(K) if time_steps else None
        self.loops = tuple(
            name
            for name in LOOP_NAMES  # RPFC and ISMC loops
            if getattr(self.design, name).records_sliding
        )
        self.state: FlightControllerState  # set by _start, at the first sample

    def _start(
        self,
        lo: int,
        N: int,
        ins: RunInputs,
        outs: RunOutputs,
        ext: FlightExtras,
        work: NDArray[np.float64],
        *rest: object,
    ) -> int:
        kmax = self.parts["start"](lo, N, ins, outs, ext, work, *rest)
        x = work[0, _X : _X + STATE_SIZE]
        x_meas = x if self.noise is None else x + self.noise[0]
        self.state = flight_control_initial_state(self.design, x_meas)
        return int(kmax)

    def _controls(
        self,
        lo: int,
        N: int,
        k: int,
        ins: RunInputs,
        outs: RunOutputs,
        ext: FlightExtras,
        work: NDArray[np.float64],
        *_: object,
    ) -> None:
        v = work[0]
        x = v[_X : _X + STATE_SIZE]
        x_meas = x if self.noise is None else x + self.noise[k]
        t0 = time.perf_counter()
        out, self.state = flight_control_step(self.design, self.state, x_meas, self.zeta_c[k])
        if self.times is not None:
            self.times[k] = time.perf_counter() - t0
        v[_YC : _YC + 3] = self.zeta_c[k]
        v[_DK : _DK + self.D.shape[1]] = self.D[k]
        v[_ETA : _ETA + 3] = out.attitude_command
        if self.mixer is None:  # the cascade's mixer (the paper's "+" frame)
            v[_OC : _OC + 4] = out.rotor_command
            outs.clipped[0] += out.clipped
        else:  # the same thrust and moment through the run's own mixer
            outs.clipped[0] += self.mixer(out.thrust, out.moment, ins, 0, v[_OC : _OC + 4])
        for name, b, u in ((LOOP_NAMES[0], _LT, out.force), (LOOP_NAMES[1], _LR, out.moment)):
            v[b + _U : b + _U + 3] = u
            if name in self.loops:
                st = getattr(self.state, name)
                v[b + _U0 : b + _U0 + 3], v[b + _U1 : b + _U1 + 3] = st.u0, st.u1
                v[b + _SIG : b + _SIG + 3] = st.sigma

    def _plant(
        self,
        lo: int,
        N: int,
        k: int,
        ins: RunInputs,
        outs: RunOutputs,
        ext: FlightExtras,
        work: NDArray[np.float64],
        alive: NDArray[np.bool_],
        *rest: object,
    ) -> int:
        try:
            return int(self.parts["plant"](lo, N, k, ins, outs, ext, work, alive, *rest))
        except (ValueError, OverflowError, ZeroDivisionError):  # math.cos(inf) and kin
            outs.status[0], outs.step[0], alive[0] = FlightStatus.NON_FINITE.code, k + 1, False
            return 1

    def run(self, notes: list[str]) -> FlightResult:
        """Fly; per sample: control, record, delay and saturate, integrate, check."""
        K, ins = self.t.size, self.inputs
        extras = FlightExtras(np.zeros(K * RECORD_WIDTH), *no_extras()[1:])
        outs = run_outputs(1)
        block = python_block(
            start=self._start,
            _controls=self._controls,
            plant=self._plant,
            finish=self.parts["finish"],
        )
        start = time.perf_counter()
        block(0, 1, ins, outs, extras, *lockstep.work_arrays(0, 1, ins))
        elapsed = time.perf_counter() - start
        step = int(outs.step[0])
        n = K if step < 0 else step
        blocks, signals = record_views(extras.record, K, n, self.loops)
        return _result(
            self.scenario,
            self.t[:n],
            self.zeta_c[:n],
            blocks,
            signals,
            FlightStatus.from_code(int(outs.status[0])),
            None if step < 0 else step,
            self.lim,
            clipped=int(outs.clipped[0]),
            engine="python",
            elapsed=elapsed,
            notes=notes,
            saturated=outs.sat[0],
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
    metrics: FlightMetrics | None = None,
    compile_s: float = 0.0,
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
        metrics=metrics,
        compile_s=compile_s,
    )


def _from_compiled(
    scenario: Scenario, out: compiled.CompiledFlight, lim: LimitsSpec, compile_s: float = 0.0
) -> FlightResult:
    """The result of a compiled flight; ``compile_s`` seconds of numba compilation within
    the kernel's first call are reported apart from the flight time (and in a note)."""
    notes: list[str] = []
    if compile_s >= 0.05:
        notes.append(f"compiled the kernels in {compile_s:.1f} s (first run; cached after)")
    metrics = None
    n = out.t.size
    if out.status is FlightStatus.OK and n:  # flown whole: the kernel's metric row
        row = out.metrics.copy()
        finish_metrics(row[None, :], np.array([float(n)]))
        metrics = FlightMetrics(
            ise=dict(zip(ISE_KEYS, row[MET_ISE : MET_ISE + len(ISE_KEYS)].tolist(), strict=True)),
            msv=dict(zip(MSV_KEYS, row[MET_MSV : MET_MSV + len(MSV_KEYS)].tolist(), strict=True)),
            max_tilt_deg=float(row[MET_MAX_TILT]),
        )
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
        elapsed=max(0.0, out.elapsed - compile_s),  # compiling happens inside the call
        notes=notes,
        saturated=out.saturated,
        samples=max(1, n),
        step_time={},
        metrics=metrics,
        compile_s=compile_s,
    )
