"""One sample of a flight, written once: the parts every compiled engine schedules.

A block of flights (one flight for :func:`rpfc.simulate`, up to
:data:`~rpfc.sim.lockstep.BLOCK` in a campaign's lockstep kernel) is advanced sample by
sample; each part below runs for every live flight of the block before the next part,
on the flight's row of work memory (:data:`~rpfc.sim.layout.WORK_ROW`: every address of
a flight's sample is one base pointer plus a constant). The order of a sample is:

1. :func:`start`: at k = 0, the state, the loops' states and their laws' reset (eq. 26);
2. :func:`controls`: the loops' states from the (measured) state, the command zeta_c(k)
   and the disturbance inputs, the translational law, its limits, the cascade's force
   limit and the attitude command (eqs. 76, 82-85), the rotational law, its limits and
   the mixer (eqs. 86-89);
3. :func:`plant`: the metrics and the record of sample k, the actuators (delay,
   saturation), the integrator stages from k to k + 1, the checks.

The per-sample functions (:mod:`rpfc.control.kernel`, :mod:`rpfc.quadrotor`,
:mod:`rpfc.sim.harness`, and the loops' blocks of the row: :mod:`rpfc.sim.sample_loops`)
are plain Python; compiled, they are inlined into the parts
(:func:`rpfc._jit.jitable`). The inputs are the named tuples of
:mod:`rpfc.sim.packing`.

The plant is the paper's (:mod:`rpfc.quadrotor.dynamics`, "+" frame) or, for a flight
whose ``RunInputs.plant`` is :data:`~rpfc.sim.packing.PLANT_XFRAME` (a ``[vehicle]
preset``), the Crazyflie's (:mod:`rpfc.quadrotor.cf_plant`: "x" frame, quadratic rotor
curves, linear drag), in the compiled variants of :mod:`rpfc.sim.sample_xframe`: the
same parts with the Crazyflie's mixer (:func:`_mixer`), the lanes' parameters
(:func:`lane_rows_into`) and integrator stages in place of the paper's, as compile-time
constants, so the paper's parts are unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable, njit
from rpfc.quadrotor.cascade import attitude_command_into, mixer_into, rotor_speeds
from rpfc.quadrotor.dynamics import (
    INPUT_SIZE,
    LANE_PARAMETERS,
    STATE_SIZE,
    attitude_trig_into,
    controller_states_into,
    controller_states_of_trig,
    lane_parameters_into,
)
from rpfc.quadrotor.integrators import step_lanes
from rpfc.quadrotor.limits import gave_up, limit_force_into, priority_mixer_into
from rpfc.quadrotor.params import P_CD, P_CL, P_L
from rpfc.sim.commands import command_sample_into
from rpfc.sim.disturbances import IN_INERTIAL_FORCE, disturbance_input_into
from rpfc.sim.harness import (
    actuate_into,
    max_tilt_of,
    metrics_sample_into,
    record_sample_into,
    status_code,
    tilt_count_after,
)
from rpfc.sim.layout import (
    LOOP_START,
    MET_MAX_TILT,
    OPT_MAX_THRUST,
    OPT_MAX_TILT,
    OPT_MIN_THRUST,
    OPT_OMEGA_MAX,
    OPT_OMEGA_MIN,
    W_DISTURBANCE,
    WORK_START,
    WORK_WIDTH,
)
from rpfc.sim.packing import FlightExtras, Lanes, RunInputs, RunOutputs
from rpfc.sim.sample_loops import (
    ROTATIONAL,
    TRANSLATIONAL,
    loop_applied,
    loop_law,
    loop_limit,
    reset_loop,
)

__all__ = [
    "LANE_SIZE",
    "MIXED_ROWS",
    "MIX_ROWS",
    "VECTOR_PARTS",
    "controls",
    "controls_free",
    "controls_variant",
    "finish",
    "lane_rows_into",
    "plain_parts",
    "plant",
    "start",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

for _helper in (
    attitude_command_into,
    mixer_into,
    limit_force_into,
    priority_mixer_into,
    gave_up,
    lane_parameters_into,
):
    jitable(_helper)  # inlined into the compiled parts

NX, ND = STATE_SIZE, INPUT_SIZE - W_DISTURBANCE
# Offsets in a flight's row (module-level integers: numba reads them as constants).
_X, _XM = WORK_START["x"], WORK_START["x_measured"]
_TRIG = WORK_START["trig"]
_ETA, _YC, _OC, _DK = (WORK_START[n] for n in ("eta_c", "zeta_c", "omega_c", "d"))
_FZ, _CTILT, _MINCT = WORK_START["Fz"], WORK_START["ctilt"], WORK_START["min_ctilt"]
_CFROM = WORK_START["command_from"]
_LT, _LR = TRANSLATIONAL, ROTATIONAL  # the loops' blocks (rpfc.sim.sample_loops)
# Offsets in a loop's block (rpfc.sim.layout.LOOP_BLOCK).
_LX, _SIG, _APPL = LOOP_START["x"], LOOP_START["sigma"], LOOP_START["applied"]
_U, _U0, _U1 = LOOP_START["u"], LOOP_START["u0"], LOOP_START["u1"]

#: Limits in the controls (a compile-time constant; False in their "free" variant).
_LIMITS = True
#: Every loop couples only the same axis (a compile-time constant; True in the "axes"
#: variants, for runs whose matrices pass rpfc.control.kernel.axes_decoupled).
_AXES = False
#: Rows of the lanes' plant parameters (:class:`~rpfc.sim.packing.Lanes`; a constant,
#: :data:`~rpfc.quadrotor.cf_plant.PARAMETER_SIZE` in the Crazyflie's variant).
LANE_SIZE = LANE_PARAMETERS


@jitable
def lane_rows_into(ins: RunInputs, r: int, p: FloatArray, f: int) -> None:
    """Column ``f`` of the lanes' plant parameters ``p``: run ``r``'s paper plant."""
    lane_parameters_into(ins.pp[r], p, f)


@jitable
def _mixer(Fz: float, ur: FloatArray, ins: RunInputs, r: int, oc: FloatArray) -> bool:
    """The rotor commands of run ``r`` (eqs. 86-89, the paper's "+" frame); True if
    clipped. The per-flight mixer a variant replaces (the Crazyflie's); the compiled paper
    parts run the same arithmetic across the flights instead (:func:`_mixer_lanes`)."""
    return mixer_into(Fz, ur, ins.pc[r], oc)


#: Rows of ``Lanes.mix``: F_z, the moment (3), the vehicle's C_L, C_D and arm, and 1.0
#: for a flight whose rotor commands the plain mixer gives (0.0: none, or the limits').
MIX_ROWS = 8
_MIX_NEED = 7
#: Rows of ``Lanes.mixed``: the four rotor speeds, then 1.0 where the mixer clipped.
MIXED_ROWS = 5
_MIX_CLIPPED = 4
#: The paper's mixer runs across the flights (a compile-time constant; False in the
#: Crazyflie's variant, whose mixer :func:`_mixer` runs per flight).
_MIX_LANES = True


@jitable
def _mixer_lanes(
    lo: int, N: int, ins: RunInputs, outs: RunOutputs, work: FloatArray, lanes: Lanes
) -> None:
    """The paper's mixer for each flight marked in ``lanes.mix``, as the same arithmetic
    (:func:`~rpfc.quadrotor.cascade.rotor_speeds`, what :func:`_mixer` runs) across the
    flights: gathered into columns, the divisions and square roots are vectorised (one
    instruction for 4 or 8 flights costs as much as for one), then written to the rows."""
    m, o = lanes.mix, lanes.mixed
    for f in range(N):
        if m[_MIX_NEED, f] != 0.0:
            r = lo + f
            m[0, f] = work[f, _FZ]
            for i in range(3):
                m[1 + i, f] = work[f, _LR + _U + i]
            m[4, f], m[5, f], m[6, f] = ins.pc[r, P_CL], ins.pc[r, P_CD], ins.pc[r, P_L]
    for f in range(N):  # vectorised (the columns of a flight not marked: never read)
        w0, w1, w2, w3, clipped = rotor_speeds(
            m[0, f], m[1, f], m[2, f], m[3, f], m[4, f], m[5, f], m[6, f]
        )
        o[0, f], o[1, f], o[2, f], o[3, f] = w0, w1, w2, w3
        o[_MIX_CLIPPED, f] = 1.0 if clipped else 0.0
    for f in range(N):
        if m[_MIX_NEED, f] != 0.0:
            for i in range(4):
                work[f, _OC + i] = o[i, f]
            if o[_MIX_CLIPPED, f] != 0.0:
                outs.clipped[lo + f] += 1


@jitable
def _measure(v: FloatArray, ext: FlightExtras, k: int) -> float:
    """The loops' states at sample ``k`` and cos of the true tilt: from the state the
    controllers measure (with noise) or the state itself, with the cos and sin of its
    Euler angles that the plant computed (the row's ``trig``)."""
    x, c = v[_X : _X + NX], v[_TRIG : _TRIG + 6]
    xt, xr = v[_LT + _LX : _LT + _LX + 6], v[_LR + _LX : _LR + _LX + 6]
    if ext.noise.shape[0] == 0:
        return controller_states_of_trig(x, c[0], c[1], c[2], c[3], xt, xr)
    xm = v[_XM : _XM + NX]
    for i in range(NX):
        xm[i] = x[i] + ext.noise[k, i]
    controller_states_into(xm, xt, xr)
    return c[0] * c[2]  # the metric: the true state's cos(Phi) cos(Theta)


@jitable
def _record(v: FloatArray, ext: FlightExtras, K: int, k: int) -> None:
    """Sample ``k`` into the flight's record (when it has one)."""
    if ext.record.shape[0] == 0:
        return
    t, r = _LT, _LR
    record_sample_into(
        ext.record,
        K,
        k,
        v[_X : _X + NX],
        v[_ETA : _ETA + 3],
        v[_OC : _OC + 4],
        v[t + _U : t + _U + 3],
        v[r + _U : r + _U + 3],
        v[t + _U0 : t + _U0 + 3],
        v[t + _U1 : t + _U1 + 3],
        v[t + _SIG : t + _SIG + 3],
        v[r + _U0 : r + _U0 + 3],
        v[r + _U1 : r + _U1 + 3],
        v[r + _SIG : r + _SIG + 3],
    )


@jitable
def _command_from(ins: RunInputs, work: FloatArray, lo: int, f: int) -> float:
    """The first flight of the block (index) with the command of flight ``f``: that of
    flight ``f - 1`` when their command parameters and periods are the same bit for bit
    (so are their commands, computed once), else ``f`` itself."""
    if f == 0 or not _same(ins.dt[lo + f], ins.dt[lo + f - 1]):
        return float(f)
    a, b = ins.cmd[lo + f], ins.cmd[lo + f - 1]
    for i in range(a.shape[0]):
        if not _same(a[i], b[i]):
            return float(f)
    return work[f - 1, _CFROM]


@jitable
def _same(a: float, b: float) -> bool:
    """``a`` and ``b`` are the same number, the sign of a zero included (NaN: never)."""
    return a == b and (a != 0.0 or math.copysign(1.0, a) == math.copysign(1.0, b))


def _start_py(
    lo: int,
    N: int,
    ins: RunInputs,
    outs: RunOutputs,
    ext: FlightExtras,
    work: FloatArray,
    alive: BoolArray,
    tilt_count: IntArray,
) -> int:
    """Reset the outputs and the rows of flights ``lo .. lo + N - 1`` at their initial
    state; returns the most samples of the block."""
    if work.shape[1] != WORK_WIDTH or ins.Kx.shape[3] != 6 or ins.pp.shape[1] != 9:
        raise ValueError("compiled block: unexpected array shapes")
    kmax = 0
    for f in range(N):
        r = lo + f
        v = work[f]
        kmax = max(kmax, ins.K[r])
        alive[f] = True
        tilt_count[f] = 0
        v[_MINCT] = 1.0
        for i in range(NX):
            v[_X + i] = ins.x0[r, i]
        for i in range(outs.metrics.shape[1]):
            outs.metrics[r, i] = 0.0
        for i in range(4):
            outs.sat[r, i] = 0.0
        outs.status[r] = 0
        outs.step[r] = -1
        outs.clipped[r] = 0
        v[_CFROM] = _command_from(ins, work, lo, f)
        attitude_trig_into(v[_X : _X + NX], v[_TRIG : _TRIG + 6])
        v[_CTILT] = _measure(v, ext, 0)
        reset_loop(v, _LT, ins.S[r, 0])
        reset_loop(v, _LR, ins.S[r, 1])
    return kmax


def _controls_py(
    lo: int,
    N: int,
    k: int,
    ins: RunInputs,
    outs: RunOutputs,
    ext: FlightExtras,
    work: FloatArray,
    alive: BoolArray,
    lanes: Lanes,
) -> None:
    """Sample ``k`` of the block's flights up to the rotor commands (the mixer's
    columns in ``lanes``)."""
    if work.shape[1] != WORK_WIDTH or ins.Kx.shape[2] != 3 or ins.Kx.shape[3] != 6:
        raise ValueError("compiled block: unexpected array shapes")  # sizes known past here
    if k > 0:
        for f in range(N):
            if alive[f]:
                work[f, _CTILT] = _measure(work[f], ext, k)
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            t = k * ins.dt[r]
            g = int(v[_CFROM])
            if g != f and alive[g]:  # the command of an earlier flight: computed already
                for i in range(3):
                    v[_YC + i] = work[g, _YC + i]
            else:
                command_sample_into(ins.cmd[r], t, v[_YC : _YC + 3])
            disturbance_input_into(ins.dist[r], t, v[_DK : _DK + ND])
            if ext.wind.shape[0] > 0:
                for i in range(3):
                    v[_DK + IN_INERTIAL_FORCE + i] += ext.wind[k, i]
            if ext.zeta_c.shape[0] > 0:
                for i in range(3):
                    ext.zeta_c[k, i] = v[_YC + i]
    for f in range(N):  # translational loop
        if alive[f]:
            loop_law(work[f], _LT, _YC, ins, lo + f, 0, _AXES)
    for f in range(N):  # its limits and the attitude command
        if alive[f]:
            r = lo + f
            v = work[f]
            ut, eta_c = v[_LT + _U : _LT + _U + 3], v[_ETA : _ETA + 3]
            if _LIMITS:
                loop_limit(v, _LT, ins, r, 0, k)
            if _LIMITS and math.isfinite(ins.opts[r, OPT_MAX_TILT]):  # tilt limit, thrust cap
                fa = v[_LT + _APPL : _LT + _APPL + 3]
                opt = ins.opts[r]
                limit_force_into(
                    ut, ins.pc[r], opt[OPT_MAX_TILT], opt[OPT_MIN_THRUST], opt[OPT_MAX_THRUST], fa
                )
                loop_applied(v, _LT, ins, r, 0)
                v[_FZ] = attitude_command_into(fa, ins.pc[r], eta_c)
            else:
                v[_FZ] = attitude_command_into(ut, ins.pc[r], eta_c)
    for f in range(N):  # rotational loop
        if alive[f]:
            loop_law(work[f], _LR, _ETA, ins, lo + f, 1, _AXES)
    for f in range(N):  # its limits and the mixer
        lanes.mix[_MIX_NEED, f] = 0.0
        if alive[f]:
            r = lo + f
            v = work[f]
            ur, oc = v[_LR + _U : _LR + _U + 3], v[_OC : _OC + 4]
            if _LIMITS:
                loop_limit(v, _LR, ins, r, 1, k)
            if _LIMITS and math.isfinite(ins.opts[r, OPT_MAX_TILT]):  # mixer priority
                ma = v[_LR + _APPL : _LR + _APPL + 3]
                omin, omax = ins.opts[r, OPT_OMEGA_MIN], ins.opts[r, OPT_OMEGA_MAX]
                priority_mixer_into(v[_FZ], ur, ins.pc[r], omin, omax, oc, ma)
                if gave_up(ur, ma):
                    outs.clipped[r] += 1
                loop_applied(v, _LR, ins, r, 1)
            elif _MIX_LANES:
                lanes.mix[_MIX_NEED, f] = 1.0  # below, across the flights
            elif _mixer(v[_FZ], ur, ins, r, oc):
                outs.clipped[r] += 1
    if _MIX_LANES:
        _mixer_lanes(lo, N, ins, outs, work, lanes)


def _plant_py(
    lo: int,
    N: int,
    k: int,
    ins: RunInputs,
    outs: RunOutputs,
    ext: FlightExtras,
    work: FloatArray,
    alive: BoolArray,
    queue: FloatArray,
    depth: IntArray,
    tilt_count: IntArray,
    lanes: Lanes,
) -> int:
    """The metrics and the record of sample ``k``, the actuators and the plant from
    ``k`` to ``k + 1`` for the block's flights, then the checks; returns how many
    flights ended. The plant is integrated across the flights, in ``lanes``: the
    actuators and the disturbance inputs write its input there (``lanes.w``), and the
    new state and its trig are copied to the flights' rows."""
    if work.shape[1] != WORK_WIDTH or ins.pp.shape[1] != 9:
        raise ValueError("compiled block: unexpected array shapes")
    ended = 0
    x, w, trig = lanes.x, lanes.w, lanes.trig
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            metrics_sample_into(
                outs.metrics[r], v[_YC : _YC + 3], v[_ETA : _ETA + 3], v[_X : _X + NX]
            )
            if v[_CTILT] < v[_MINCT]:
                v[_MINCT] = v[_CTILT]
            _record(v, ext, ins.K[r], k)
            omin, omax = ins.opts[r, OPT_OMEGA_MIN], ins.opts[r, OPT_OMEGA_MAX]
            actuate_into(
                queue[f, : depth[f]], k, v[_OC : _OC + 4], omin, omax, outs.sat[r], w[:, f]
            )
            if k == ins.K[r] - 1:  # flown to the end
                alive[f] = False
                ended += 1
            else:
                for i in range(ND):
                    w[W_DISTURBANCE + i, f] = v[_DK + i]
    # the plant from k to k + 1, across the flights (rpfc.quadrotor.integrators); a live
    # flight's lane holds its state and trig from the step before (copied to its row
    # then), a flight that has ended is integrated again from its row
    for f in range(N):
        if k == 0 or not alive[f]:
            for i in range(NX):
                x[i, f] = work[f, _X + i]
            for i in range(6):
                trig[i, f] = work[f, _TRIG + i]
    step_lanes(x, w, lanes.p, lanes.dt, lanes.rk4, lanes.k, lanes.tmp, trig, N, True)
    for f in range(N):
        if alive[f]:
            for i in range(NX):
                work[f, _X + i] = x[i, f]
            for i in range(6):
                work[f, _TRIG + i] = trig[i, f]
    for f in range(N):  # the checks
        if alive[f]:
            r = lo + f
            x = work[f, _X : _X + NX]
            tilt_count[f] = tilt_count_after(x, ins.opts[r], tilt_count[f])
            code = status_code(x, ins.opts[r], tilt_count[f])
            if code != 0:
                outs.status[r] = code
                outs.step[r] = k + 1
                alive[f] = False
                ended += 1
    return ended


def _finish_py(lo: int, N: int, outs: RunOutputs, work: FloatArray) -> None:
    """The largest tilt of each flight of the block (rad)."""
    for f in range(N):
        outs.metrics[lo + f, MET_MAX_TILT] = max_tilt_of(work[f, _MINCT])


# Compiled without reference counting (numba counts the references to every array view
# it creates, an atomic operation each): about 1.5x faster. The parts allocate nothing.
# The plant's arrays never overlap: noalias lets LLVM vectorise its loops across flights.
start = njit(_start_py, refcounts=False)
plant = njit(_plant_py, refcounts=False, noalias=True)
finish = njit(_finish_py, refcounts=False)
_CONTROLS: dict[tuple[bool, bool, str], Any] = {}


def controls_variant(limits: bool, axes: bool, maths: str) -> Any:
    """The compiled controls with or without the limits' code, for runs whose loops
    couple only the same axis (``axes``) or any runs, with the ``maths`` special
    functions (made once each)."""
    key = (limits, axes, maths)
    if key not in _CONTROLS:
        name = ("" if limits else "free") + ("_axes" if axes else "")
        name = (name + ("_" + maths if maths != "ieee" else "")).strip("_")
        constants = {"_LIMITS": limits, "_AXES": axes}
        if name:
            _CONTROLS[key] = njit(
                _controls_py, variant=name, constants=constants, maths=maths, refcounts=False
            )
        else:
            _CONTROLS[key] = njit(_controls_py, refcounts=False)
    return _CONTROLS[key]


controls = controls_variant(True, False, "ieee")
controls_free = controls_variant(False, False, "ieee")
#: The parts with the vector special functions (rpfc._vecmath), by name.
VECTOR_PARTS = {
    "start": njit(_start_py, variant="vector", maths="vector", refcounts=False),
    "plant": njit(_plant_py, variant="vector", maths="vector", refcounts=False, noalias=True),
    "controls": controls_variant(True, False, "vector"),
    "controls_free": controls_variant(False, False, "vector"),
}


def plain_parts() -> dict[str, Callable[..., Any]]:
    """The parts as plain Python, under the names the block schedule calls them."""
    return {"start": _start_py, "_controls": _controls_py, "plant": _plant_py, "finish": _finish_py}
