"""The compiled kernels' inputs and outputs, as named tuples, built by one packing function.

Every compiled engine (one flight, a batch of flights one by one, lockstep blocks) takes
the same three named tuples (numba accepts them; fields are read by name, never by
position): :class:`RunInputs`, one row per run; :class:`RunOutputs`, written by the
kernel; :class:`FlightExtras`, what only a single recorded flight has (its record, wind
and measurement noise). :func:`pack_runs` builds the inputs from validated scenarios.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NamedTuple, Protocol, TypeAlias, TypeGuard, TypeVar, cast

import numpy as np
from numpy.typing import NDArray

from rpfc.errors import SimulationError
from rpfc.quadrotor.dynamics import ROTOR_SPEEDS, STATE_SIZE, hover_state
from rpfc.quadrotor.params import (
    P_CL,
    P_G,
    P_M,
    VECTOR_SIZE,
    factor_row,
    hover_squared,
    valid_vectors,
)
from rpfc.sim.commands import COMMAND_PARAMETERS
from rpfc.sim.designs import flight_packs
from rpfc.sim.disturbances import DISTURBANCE_PARAMETERS
from rpfc.sim.layout import METRICS_WIDTH, OPTION_NAMES, RECORD_WIDTH
from rpfc.sim.signals import measurement_noise, plant_options
from rpfc.sim.xframe import XFRAME_ROW, xframe_rows

if TYPE_CHECKING:
    from rpfc.control.kernel import GainPack, LimitPack
    from rpfc.quadrotor.params import QuadrotorParams
    from rpfc.sim.conditions import LimitsSpec
    from rpfc.sim.sections import CommandSpec, DisturbanceSpec
    from rpfc.sim.specs import MismatchSpec, Scenario
    from rpfc.sim.user import UserCommand, UserDisturbance

__all__ = [
    "INTEGRATOR_CODES",
    "PLANT_CODES",
    "PLANT_XFRAME",
    "FlightExtras",
    "Lanes",
    "RunInputs",
    "RunOutputs",
    "flight_extras",
    "no_extras",
    "pack_runs",
    "packable",
    "run_outputs",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Integrator codes of the compiled kernels (``[simulation] integrator``).
INTEGRATOR_CODES = {"rk4": 0, "euler": 1}
#: Plant codes (``RunInputs.plant``): the paper's, or a Crazyflie's (``[vehicle] preset``,
#: :mod:`rpfc.sim.sample_xframe`).
PLANT_CODES = {"paper": 0, "xframe": 1}
PLANT_XFRAME = PLANT_CODES["xframe"]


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
    plant: IntArray  # (R,) plant code (PLANT_CODES)
    xf: FloatArray  # (R, 0), or (R, 2 PARAMETER_SIZE) with a Crazyflie run (rpfc.sim.xframe)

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
    flights (:func:`~rpfc.quadrotor.integrators.step_lanes`). Parameters filled once per
    block, the rest work."""

    x: FloatArray  # (16, N) the state being integrated
    w: FloatArray  # (13, N) the plant input held over the step
    p: FloatArray  # (14, N) the plant vehicle vector (RunInputs.pp), reciprocals (dynamics)
    dt: FloatArray  # (N,) control period, s
    rk4: BoolArray  # (N,) the flight integrates with RK4 (else explicit Euler)
    k: FloatArray  # (4, 16, N) the stages' derivatives
    tmp: FloatArray  # (16, N) a stage's state
    trig: FloatArray  # (6, N) cos, sin of the Euler angles
    mix: FloatArray  # (8, N) the mixer's inputs (rpfc.sim.sample.MIX_ROWS), the controls'
    mixed: FloatArray  # (5, N) its rotor speeds and a clipped flag (sample.MIXED_ROWS)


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


def flight_extras(scenario: Scenario, record: bool) -> FlightExtras:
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
        plant=np.zeros(R, dtype=np.int64),
        xf=np.zeros((R, 0)),
    )


_VehicleKey: TypeAlias = "tuple[QuadrotorParams, MismatchSpec]"
#: A packed row's values (:data:`_ROW_FIELDS`) and the runs of each group of designs.
_Row: TypeAlias = "tuple[FloatArray | None, FloatArray | None, float, int, int, FloatArray, int]"
_Groups: TypeAlias = (
    "dict[tuple[int, ...], tuple[tuple[GainPack, GainPack, LimitPack, LimitPack], list[int]]]"
)
_VEHICLE_ROWS: dict[_VehicleKey, tuple[FloatArray, FloatArray, FloatArray]] = {}
_XFRAME_ROWS: dict[_VehicleKey, FloatArray] = {}  # the Crazyflie's RunInputs.xf rows


def _vehicle_rows(sc: Scenario) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The hover state and vehicle vector of the plant (the mismatch applied) and the
    vehicle vector the controller knows, remembered by (vehicle, mismatch): the runs of a
    campaign share them (a controller grid, paired draws)."""
    key = (sc.vehicle, sc.mismatch)
    rows = _VEHICLE_ROWS.get(key)
    if rows is None:
        if sc.vehicle.preset is not None:  # a Crazyflie: its own rows (rpfc.sim.xframe)
            x0, xf = xframe_rows(sc)
            _XFRAME_ROWS[key] = xf
            rows = (x0, sc.vehicle.as_vector(), sc.vehicle.as_vector())
        else:
            plant = sc.plant_vehicle
            rows = (hover_state(plant), plant.as_vector(), sc.vehicle.as_vector())
        if len(_VEHICLE_ROWS) >= 4096:
            _VEHICLE_ROWS.clear()
            _XFRAME_ROWS.clear()
        _VEHICLE_ROWS[key] = rows
    return rows


def _pack_row(
    sc: Scenario, r: int, limits: LimitsSpec | None, controls: bool, groups: _Groups
) -> _Row:
    """Row ``r``'s values from the validated scenario ``sc``, in :data:`_ROW_FIELDS` order
    (the signal parameters None unless ``controls``). The loops' packs are gathered in
    ``groups`` (packs -> rows) and written by :func:`_fill_packs`, once per distinct
    design."""
    cmd = dist = None
    if controls:
        packs = _remembered(
            (sc.controller, sc.vehicle, sc.simulation, sc.limits, sc.actuators),
            lambda: flight_packs(sc),
        )
        cmd = _remembered((sc.command,), lambda: _parameters(sc.command))
        dist = _remembered((sc.disturbance,), lambda: _parameters(sc.disturbance))
    sim = sc.simulation
    lim = sc.limits if limits is None else limits
    parts = (sc.actuators, sim, sc.limits, lim, sc.vehicle)
    opts = _remembered(parts, lambda: plant_options(sc, lim))
    code = PLANT_CODES["paper" if sc.vehicle.preset is None else "xframe"]
    integ = INTEGRATOR_CODES[sim.integrator]
    values = (cmd, dist, sim.dt, sim.samples, integ, opts, code)  # the vehicles: after
    if controls:  # last: a row that raised above is in no group
        key = tuple(map(id, packs))  # the designs are cached: equal designs, same objects
        group = groups.get(key)
        if group is None:
            rows: list[int] = []
            groups[key] = group = (packs, rows)
        group[1].append(r)
    return values


#: The fields :func:`_pack_row` gives, in its order.
_ROW_FIELDS = ("cmd", "dist", "dt", "K", "integ", "opts", "plant")


def _vehicle_columns(
    scenarios: list[Scenario],
) -> tuple[FloatArray, FloatArray, FloatArray, dict[int, Exception]]:
    """The hover states, plant vectors (the mismatch applied) and controller vectors of
    the packed ``scenarios``, and those whose plant is refused (index -> the error).

    A paper plant's vector is computed for all runs at once (the vehicle's vector times
    the mismatch's :func:`~rpfc.quadrotor.params.factor_vector`, what
    :attr:`~rpfc.sim.specs.Scenario.plant_vehicle` holds, bit for bit) and checked by
    :func:`~rpfc.quadrotor.params.valid_vectors`; a run it refuses, and a Crazyflie, is
    built one by one (:func:`_vehicle_rows`: the declaration's own check and error)."""
    n = len(scenarios)
    x0, pp, pc = np.zeros((n, STATE_SIZE)), np.empty((n, VECTOR_SIZE)), np.empty((n, VECTOR_SIZE))
    vectors: dict[int, list[float]] = {}  # id -> vector (the objects live through the call)
    factors: dict[int, list[float]] = {}
    paper: list[int] = []
    pcs: list[list[float]] = []
    pps: list[list[float]] = []
    for j, sc in enumerate(scenarios):
        if sc.vehicle.preset is None:
            v, m = sc.vehicle, sc.mismatch
            pv = vectors.get(id(v))
            if pv is None:
                pv = vectors[id(v)] = v.as_vector().tolist()
            fv = factors.get(id(m))
            if fv is None:
                fv = factors[id(m)] = factor_row(**m.factors)
            pcs.append(pv)
            pps.append(fv)
            paper.append(j)
    own = np.ones(n, dtype=bool)
    if paper:
        at = np.asarray(paper, dtype=np.intp)
        pc[at] = np.array(pcs, dtype=np.float64)
        with np.errstate(over="ignore", under="ignore"):  # refused below, as declared
            pp[at] = np.array(pps, dtype=np.float64) * pc[at]
        ok = valid_vectors(pp[at])
        good = at[ok]
        hover = np.sqrt(hover_squared(pp[good, P_M], pp[good, P_G], pp[good, P_CL]))
        x0[good, ROTOR_SPEEDS] = hover[:, None]
        own[good] = False
    refused: dict[int, Exception] = {}
    for j in map(int, np.flatnonzero(own)):
        try:
            x0[j], pp[j], pc[j] = _vehicle_rows(scenarios[j])
        except Exception as exc:  # recorded as the run's status
            refused[j] = exc
    return x0, pp, pc, refused


def _fill_rows(ins: RunInputs, rows: list[int], values: list[_Row]) -> None:
    """The packed rows' values into ``ins`` (one assignment per field)."""
    if not rows:
        return
    idx = np.asarray(rows, dtype=np.intp)
    for name, column in zip(_ROW_FIELDS, zip(*values, strict=True), strict=True):
        if column[0] is not None:
            getattr(ins, name)[idx] = np.array(column)


def _fill_packs(ins: RunInputs, groups: _Groups) -> None:
    """The gains and limits of both loops into the rows of each group of runs that share
    their designs (one assignment per field and group, broadcast over its rows)."""
    for (gt, gr, mt, mr), rows in groups.values():
        idx = np.asarray(rows, dtype=np.intp)
        for j, (pk, lp) in enumerate(((gt, mt), (gr, mr))):
            ins.rp[idx, j] = pk.is_rpfc
            ins.Kx[idx, j], ins.Kc[idx, j], ins.S[idx, j] = pk.Kx, pk.Kc, pk.S
            ins.Ks[idx, j], ins.AmI[idx, j], ins.Bm[idx, j] = pk.Ksigma, pk.SAmI, pk.SB
            ins.lim[idx, j], ins.mode[idx, j] = lp.limited, lp.mode
            ins.lower[idx, j], ins.upper[idx, j] = lp.lower, lp.upper
            ins.rate_dt[idx, j] = lp.rate_dt


#: Rows the runs of a campaign share, remembered by the very section objects they are
#: made from (the base's sections, which every run that does not vary them holds): a
#: section's signal parameters, and the plant options of (actuators, simulation, limits,
#: the limits used, vehicle). By identity, not by value: -0.0 and 0.0 are equal values.
_SHARED: dict[tuple[int, ...], tuple[tuple[object, ...], object]] = {}
_T = TypeVar("_T")


class _Parameterised(Protocol):
    """A built-in command or disturbance: its parameter vector is what the kernels read."""

    def parameters(self) -> FloatArray: ...


def packable(component: object) -> TypeGuard[_Parameterised]:
    """True if the kernels can generate the signal of ``component`` (a command or a
    disturbance, or its class): it has a parameter vector, as the built-in kinds do (a
    user's object does not; :data:`rpfc.sim.engines.SUPPORT` refuses it by this test).

    Parameters
    ----------
    component : object
        A built command or disturbance, or a declared kind's class.

    Returns
    -------
    bool
        Whether it has a ``parameters()`` method.

    Examples
    --------
    >>> from rpfc.sim.commands import PaperCommand
    >>> packable(PaperCommand()), packable(lambda t: t)
    (True, False)
    """
    return callable(getattr(component, "parameters", None))


def _parameters(
    section: CommandSpec | DisturbanceSpec | UserCommand | UserDisturbance,
) -> FloatArray:
    built = section.build()
    if not packable(built):  # the engines' table refuses it before
        raise SimulationError(
            f"a {type(built).__name__} has no parameter vector: the compiled engines fly "
            "the built-in commands and disturbances (the Python engine flies any)"
        )
    return np.asarray(built.parameters(), dtype=np.float64)


def _remembered(parts: tuple[object, ...], make: Callable[[], _T]) -> _T:
    """``make()``, remembered while ``parts`` are the same objects (the row is copied
    into the inputs by the caller, never changed)."""
    key = tuple(map(id, parts))
    hit = _SHARED.get(key)
    if hit is not None and all(map(operator.is_, hit[0], parts)):  # the same length: ids
        return cast(_T, hit[1])
    row = make()
    if len(_SHARED) >= 4096:
        _SHARED.clear()
    _SHARED[key] = (parts, row)  # holds the parts: their ids are not reused meanwhile
    return row


def pack_runs(
    scenarios: Sequence[Scenario | BaseException],
    limits: LimitsSpec | None = None,
    *,
    strict: bool = False,
    controls: bool = True,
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
    groups: _Groups = {}
    packed: list[int] = []  # the rows packed, and their scenarios
    flown: list[Scenario] = []
    values: list[_Row] = []
    for r, sc in enumerate(scenarios):
        if isinstance(sc, BaseException):
            errors.append(str(sc))
            continue
        try:
            values.append(_pack_row(sc, r, limits, controls, groups))
        except Exception as exc:  # recorded as the run's status
            if strict:
                raise
            inputs.K[r] = 1
            errors.append(str(exc))
        else:
            packed.append(r)
            flown.append(sc)
            errors.append(None)
    x0, pp, pc, refused = _vehicle_columns(flown)
    if refused:
        if strict:
            raise next(iter(refused.values()))
        keep = [j for j in range(len(packed)) if j not in refused]
        for j, why in refused.items():
            inputs.K[packed[j]], errors[packed[j]] = 1, str(why)
        gone = {packed[j] for j in refused}
        for _, group in groups.values():
            group[:] = [r for r in group if r not in gone]
        packed, flown = [packed[j] for j in keep], [flown[j] for j in keep]
        values, x0, pp, pc = [values[j] for j in keep], x0[keep], pp[keep], pc[keep]
    _fill_rows(inputs, packed, values)
    idx = np.asarray(packed, dtype=np.intp)
    inputs.x0[idx], inputs.pp[idx], inputs.pc[idx] = x0, pp, pc
    _fill_packs(inputs, groups)
    return _with_xframe_rows(inputs, flown, packed), errors


def _with_xframe_rows(ins: RunInputs, flown: list[Scenario], packed: list[int]) -> RunInputs:
    """``ins`` with the Crazyflie's parameter rows (``RunInputs.xf``) of its packed
    Crazyflie runs (``flown``, the scenarios of the rows ``packed``); unchanged (``xf`` of
    width 0) without any."""
    rows = [(r, sc) for r, sc in zip(packed, flown, strict=True) if ins.plant[r] == PLANT_XFRAME]
    if not rows:
        return ins
    xf = np.zeros((ins.K.shape[0], XFRAME_ROW))
    for r, sc in rows:
        row = _XFRAME_ROWS.get((sc.vehicle, sc.mismatch))
        xf[r] = xframe_rows(sc)[1] if row is None else row
    return ins._replace(xf=xf)
