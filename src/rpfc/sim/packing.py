"""The compiled kernels' inputs and outputs, as named tuples, built by one packing function.

Every compiled engine (one flight, a batch of flights one by one, lockstep blocks) takes
the same three named tuples (numba accepts them; fields are read by name, never by
position): :class:`RunInputs`, one row per run; :class:`RunOutputs`, written by the
kernel; :class:`FlightExtras`, what only a single recorded flight has (its record, wind
and measurement noise). :func:`pack_runs` builds the inputs from validated scenarios.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from rpfc.quadrotor.dynamics import STATE_SIZE, hover_state
from rpfc.sim.commands import COMMAND_PARAMETERS
from rpfc.sim.designs import flight_packs
from rpfc.sim.disturbances import DISTURBANCE_PARAMETERS
from rpfc.sim.layout import METRICS_WIDTH, OPTION_NAMES, RECORD_WIDTH
from rpfc.sim.signals import measurement_noise, plant_options

__all__ = [
    "INTEGRATOR_CODES",
    "FlightExtras",
    "Lanes",
    "RunInputs",
    "RunOutputs",
    "flight_extras",
    "no_extras",
    "pack_runs",
    "run_outputs",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Integrator codes of the compiled kernels (``[simulation] integrator``).
INTEGRATOR_CODES = {"rk4": 0, "euler": 1}


class RunInputs(NamedTuple):
    """Everything a compiled kernel reads about each run, one row per run.

    Loop-indexed fields have the loop (0 translational, 1 rotational) second; the gain
    matrices are those of :class:`~rpfc.control.kernel.GainPack`, the limits those of
    :class:`~rpfc.control.kernel.LimitPack`.
    """

    cmd: FloatArray  # (R, COMMAND_PARAMETERS) command parameters (rpfc.sim.commands)
    dist: FloatArray  # (R, DISTURBANCE_PARAMETERS) disturbance parameters
    x0: FloatArray  # (R, 16) initial state (hover of the plant)
    pp: FloatArray  # (R, 9) plant vehicle vector (mismatch applied)
    pc: FloatArray  # (R, 9) vehicle vector the controller knows
    dt: FloatArray  # (R,) control period, s
    K: IntArray  # (R,) samples
    integ: IntArray  # (R,) integrator code (INTEGRATOR_CODES)
    rp: BoolArray  # (R, 2) the loop is RPFC
    Kx: FloatArray  # (R, 2, 3, 6)
    Kc: FloatArray  # (R, 2, 3, 3)
    S: FloatArray  # (R, 2, 3, 6) switching matrix (25)
    Ks: FloatArray  # (R, 2, 3, 3) Ksigma (48)-(49)
    AmI: FloatArray  # (R, 2, 3, 6) S (A - ins)
    Bm: FloatArray  # (R, 2, 3, 3) S B
    lim: BoolArray  # (R, 2) the loop has input limits
    mode: IntArray  # (R, 2) anti-windup code
    lower: FloatArray  # (R, 2, 3) input box
    upper: FloatArray  # (R, 2, 3)
    rate_dt: FloatArray  # (R, 2, 3) rate bound times dt
    opts: FloatArray  # (R, 10) plant-side options (rpfc.sim.layout.OPTION_NAMES)

    def rows(self, idx: NDArray[np.intp]) -> RunInputs:
        """The inputs of the runs ``idx`` (copies)."""
        return type(self)._make(a[idx] for a in self)


class RunOutputs(NamedTuple):
    """What a compiled kernel writes for each run."""

    metrics: FloatArray  # (R, 12) rpfc.sim.layout.METRIC_NAMES (kernel units)
    sat: FloatArray  # (R, 4) saturated samples per rotor
    status: IntArray  # (R,) FlightStatus code
    step: IntArray  # (R,) status step, -1: none
    clipped: IntArray  # (R,) samples the mixer clipped

    def rows(self, idx: NDArray[np.intp]) -> RunOutputs:
        """The outputs of the runs ``idx`` (copies)."""
        return type(self)._make(a[idx] for a in self)


class Lanes(NamedTuple):
    """A block's plant with the flight index innermost and contiguous (structure of
    arrays, one column per flight of the block): the integrator's stages run across the
    flights (:func:`~rpfc.quadrotor.integrators.step_lanes`), and so do the loops' laws
    (:func:`~rpfc.control.kernel.gain_law_column`; the loops' state lives here, a
    flight's work row keeps a copy of its recorded signals). Parameters and gains filled
    once per block, the rest work."""

    x: FloatArray  # (16, N) the state being integrated
    w: FloatArray  # (13, N) the plant input held over the step
    p: FloatArray  # (14, N) the plant vehicle vector (RunInputs.pp), reciprocals (dynamics)
    dt: FloatArray  # (N,) control period, s
    rk4: BoolArray  # (N,) the flight integrates with RK4 (else explicit Euler)
    k: FloatArray  # (4, 16, N) the stages' derivatives
    tmp: FloatArray  # (16, N) a stage's state
    trig: FloatArray  # (6, N) cos, sin of the Euler angles (a stage's)
    xtrig: FloatArray  # (6, N) cos, sin of the Euler angles of x(k): the loops' states, stage 1
    # the loops across the flights (0 translational, 1 rotational; the laws run in columns)
    loops: FloatArray  # (2, LOOP_WIDTH, N) each loop's block (rpfc.sim.layout.LOOP_BLOCK)
    ref: FloatArray  # (2, 3, N) each loop's reference: zeta_c, eta_c
    rp: BoolArray  # (2, N) the loop is RPFC (RunInputs.rp)
    Kx: FloatArray  # (2, 3, 6, N) the gains of RunInputs, flight index last
    Kc: FloatArray  # (2, 3, 3, N)
    S: FloatArray  # (2, 3, 6, N)
    Ks: FloatArray  # (2, 3, 3, N)
    AmI: FloatArray  # (2, 3, 6, N)
    Bm: FloatArray  # (2, 3, 3, N)
    pc: FloatArray  # (9, N) the vehicle vector the controller knows (RunInputs.pc)
    thrust: FloatArray  # (N,) F_z, N
    omega_c: FloatArray  # (4, N) the mixer's rotor commands, rad/s
    clipped: BoolArray  # (N,) the mixer clipped a negative squared speed


class FlightExtras(NamedTuple):
    """What only a single flight (a block of one) has; empty arrays for a batch."""

    record: FloatArray  # (K * RECORD_WIDTH,) flat record (rpfc.sim.layout.record_views)
    zeta_c: FloatArray  # (K, 3) the position command of each sample, m
    wind: FloatArray  # (K, 3) wind force added to the inertial force, N
    noise: FloatArray  # (K, 16) added to the state the controllers measure


def run_outputs(R: int) -> RunOutputs:
    """Zeroed outputs of ``R`` runs."""
    return RunOutputs(
        np.zeros((R, METRICS_WIDTH)),
        np.zeros((R, 4)),
        np.zeros(R, dtype=np.int64),
        np.full(R, -1, dtype=np.int64),
        np.zeros(R, dtype=np.int64),
    )


def no_extras() -> FlightExtras:
    """The extras of a batch run: none (no record, wind or noise)."""
    return FlightExtras(np.empty(0), np.empty((0, 3)), np.empty((0, 3)), np.empty((0, STATE_SIZE)))


def flight_extras(scenario: Any, record: bool) -> FlightExtras:
    """The record buffers, the wind force and the measurement noise of one flight."""
    sim = scenario.simulation
    K = sim.samples
    wind = np.empty((0, 3))
    if scenario.wind.active:
        t = np.arange(K, dtype=np.float64) * sim.dt
        wind = np.ascontiguousarray(scenario.wind.force(t, sim.dt), dtype=np.float64)
    noise = measurement_noise(scenario)
    return FlightExtras(
        np.empty(K * RECORD_WIDTH if record else 0),
        np.empty((K, 3)),
        wind,
        np.empty((0, STATE_SIZE)) if noise is None else np.ascontiguousarray(noise),
    )


def _empty_inputs(R: int) -> RunInputs:
    return RunInputs(
        cmd=np.zeros((R, len(COMMAND_PARAMETERS))),
        dist=np.zeros((R, len(DISTURBANCE_PARAMETERS))),
        x0=np.zeros((R, STATE_SIZE)),
        pp=np.zeros((R, 9)),
        pc=np.zeros((R, 9)),
        dt=np.full(R, 0.01),
        K=np.ones(R, dtype=np.int64),
        integ=np.zeros(R, dtype=np.int64),
        rp=np.zeros((R, 2), dtype=np.bool_),
        Kx=np.zeros((R, 2, 3, 6)),
        Kc=np.zeros((R, 2, 3, 3)),
        S=np.zeros((R, 2, 3, 6)),
        Ks=np.zeros((R, 2, 3, 3)),
        AmI=np.zeros((R, 2, 3, 6)),
        Bm=np.zeros((R, 2, 3, 3)),
        lim=np.zeros((R, 2), dtype=np.bool_),
        mode=np.zeros((R, 2), dtype=np.int64),
        lower=np.full((R, 2, 3), -np.inf),
        upper=np.full((R, 2, 3), np.inf),
        rate_dt=np.full((R, 2, 3), np.inf),
        opts=np.zeros((R, len(OPTION_NAMES))),
    )


_VEHICLE_ROWS: dict[tuple[Any, Any], tuple[FloatArray, FloatArray, FloatArray]] = {}


def _vehicle_rows(sc: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The hover state and vehicle vector of the plant (the mismatch applied) and the
    vehicle vector the controller knows, remembered by (vehicle, mismatch): the runs of a
    campaign share them (a controller grid, paired draws)."""
    key = (sc.vehicle, sc.mismatch)
    rows = _VEHICLE_ROWS.get(key)
    if rows is None:
        plant = sc.plant_vehicle
        rows = (hover_state(plant), plant.as_vector(), sc.vehicle.as_vector())
        if len(_VEHICLE_ROWS) >= 4096:
            _VEHICLE_ROWS.clear()
        _VEHICLE_ROWS[key] = rows
    return rows


def _pack_row(ins: RunInputs, r: int, sc: Any, limits: Any, controls: bool) -> None:
    """Row ``r`` of ``ins`` from the validated scenario ``sc`` (without the gains and the
    signal parameters unless ``controls``)."""
    if controls:
        gt, gr, mt, mr = flight_packs(sc)
        for j, (pk, lp) in enumerate(((gt, mt), (gr, mr))):
            ins.rp[r, j] = pk.is_rpfc
            ins.Kx[r, j], ins.Kc[r, j], ins.S[r, j] = pk.Kx, pk.Kc, pk.S
            ins.Ks[r, j], ins.AmI[r, j], ins.Bm[r, j] = pk.Ksigma, pk.SAmI, pk.SB
            ins.lim[r, j], ins.mode[r, j] = lp.limited, lp.mode
            ins.lower[r, j], ins.upper[r, j], ins.rate_dt[r, j] = lp.lower, lp.upper, lp.rate_dt
        ins.cmd[r] = sc.command.build().parameters()
        ins.dist[r] = sc.disturbance.build().parameters()
    ins.x0[r], ins.pp[r], ins.pc[r] = _vehicle_rows(sc)
    ins.dt[r] = sc.simulation.dt
    ins.K[r] = sc.simulation.samples
    ins.integ[r] = INTEGRATOR_CODES[sc.simulation.integrator]
    ins.opts[r] = plant_options(sc, sc.limits if limits is None else limits)


def pack_runs(
    scenarios: list[Any], limits: Any = None, *, strict: bool = False, controls: bool = True
) -> tuple[RunInputs, list[str | None]]:
    """The kernel inputs of validated scenarios, one row each, and per run None or the
    message of the error that stopped its packing (that row is left as a one-sample
    placeholder; with ``strict`` the error is raised). ``limits`` replaces every
    scenario's ``[limits]`` when given. ``controls=False`` leaves out the gains and the
    signal parameters (the Python engine runs its own loop laws and signals).

    Examples
    --------
    >>> import rpfc
    >>> ins, errors = pack_runs([rpfc.paper_scenario("rpfc", 2), ValueError("bad")])
    >>> ins.K.tolist(), ins.rp.tolist(), errors
    ([10001, 1], [[True, True], [False, False]], [None, 'bad'])
    """
    inputs = _empty_inputs(len(scenarios))
    errors: list[str | None] = []
    for r, sc in enumerate(scenarios):
        if isinstance(sc, BaseException):
            errors.append(str(sc))
            continue
        try:
            _pack_row(inputs, r, sc, limits, controls)
        except Exception as exc:  # recorded as the run's status
            if strict:
                raise
            inputs.K[r] = 1
            errors.append(str(exc))
        else:
            errors.append(None)
    return inputs, errors
