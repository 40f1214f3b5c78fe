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
:mod:`rpfc.sim.harness`) are plain Python; compiled, they are inlined into the parts
(:func:`rpfc._jit.jitable`). The inputs are the named tuples of
:mod:`rpfc.sim.packing`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable, njit
from rpfc.control.kernel import (
    gain_applied_into,
    gain_law_column,
    gain_law_into,
    gain_law_reset,
    gain_limit_into,
    gain_windup_into,
    sigma_step,
)
from rpfc.quadrotor.cascade import (
    attitude_angles,
    attitude_command_into,
    attitude_command_lanes,
    attitude_terms,
    mixer_into,
    mixer_lanes,
    rotor_speed,
    rotor_squares,
)
from rpfc.quadrotor.dynamics import (
    INPUT_SIZE,
    STATE_SIZE,
    attitude_trig_lanes,
    controller_states_into,
    controller_states_trig_into,
)
from rpfc.quadrotor.integrators import step_lanes_trig
from rpfc.quadrotor.limits import gave_up, limit_force_into, priority_mixer_into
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
    X_ANGLES,
)
from rpfc.sim.packing import FlightExtras, Lanes, RunInputs, RunOutputs

__all__ = [
    "VECTOR_PARTS",
    "controls",
    "controls_free",
    "finish",
    "plain_parts",
    "plant",
    "start",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

for _helper in (
    gain_law_into,
    attitude_command_into,
    mixer_into,
    gain_law_column,
    sigma_step,
    gain_law_reset,
    gain_limit_into,
    gain_applied_into,
    gain_windup_into,
    attitude_angles,
    attitude_command_lanes,
    attitude_terms,
    mixer_lanes,
    rotor_speed,
    rotor_squares,
    limit_force_into,
    priority_mixer_into,
    gave_up,
):
    jitable(_helper)  # inlined into the compiled parts

NX, NW, ND = STATE_SIZE, INPUT_SIZE, INPUT_SIZE - W_DISTURBANCE
# Offsets in a flight's row (module-level integers: numba reads them as constants).
_X, _XM, _W = WORK_START["x"], WORK_START["x_measured"], WORK_START["w"]
_ETA, _YC, _OC, _DK = (WORK_START[n] for n in ("eta_c", "zeta_c", "omega_c", "d"))
_FZ, _CTILT, _MINCT = WORK_START["Fz"], WORK_START["ctilt"], WORK_START["min_ctilt"]
_LT, _LR = WORK_START["translational"], WORK_START["rotational"]  # the loops' blocks
# Offsets in a loop's block (rpfc.sim.layout.LOOP_BLOCK).
_LX, _SIG, _SXP, _Q, _COMP = (LOOP_START[n] for n in ("x", "sigma", "Sx_prev", "q", "comp"))
_HOLD, _UPREV, _APPL = LOOP_START["hold"], LOOP_START["u_prev"], LOOP_START["applied"]
_U, _U0, _U1 = LOOP_START["u"], LOOP_START["u0"], LOOP_START["u1"]

_M, _N = 3, 6  # the loops' inputs and states (checked against the gains' shapes)

#: Limits in the controls (a compile-time constant; False in their "free" variant).
_LIMITS = True


@jitable
def _loop_states(lanes: Lanes, f: int, x: FloatArray) -> float:
    """The loops' states x_t, x_r of flight ``f`` from ``x``; returns cos(Phi) cos(Theta)."""
    lp = lanes.loops
    return controller_states_into(x, lp[0, _LX : _LX + 6, f], lp[1, _LX : _LX + 6, f])


@jitable
def _measure(v: FloatArray, lanes: Lanes, f: int, ext: FlightExtras, k: int) -> float:
    """The loops' states of flight ``f`` (row ``v``) at sample ``k`` and cos of the true
    tilt: from the state the controllers measure (with noise) or the state itself (with
    the cos and sin of its angles that the plant's first stage uses, ``lanes.xtrig``)."""
    x = v[_X : _X + NX]
    if ext.noise.shape[0] == 0:
        lp, tr = lanes.loops, lanes.xtrig
        return controller_states_trig_into(
            x, tr[0, f], tr[1, f], tr[2, f], tr[3, f], lp[0, _LX : _LX + 6, f], lp[1, _LX : _LX + 6, f]
        )
    xm = v[_XM : _XM + NX]
    for i in range(NX):
        xm[i] = x[i] + ext.noise[k, i]
    _loop_states(lanes, f, xm)
    return math.cos(x[X_ANGLES]) * math.cos(x[X_ANGLES + 1])  # the metric: true state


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
def _reset_loop(lanes: Lanes, j: int, f: int, S: FloatArray) -> None:
    """z(0) = S x(0) (eq. 26), i.e. sigma(0) = 0, for loop ``j`` of flight ``f``."""
    b = lanes.loops[j]
    gain_law_reset(
        S,
        b[_LX : _LX + 6, f],
        b[_SIG : _SIG + 3, f],
        b[_SXP : _SXP + 3, f],
        b[_Q : _Q + 3, f],
        b[_COMP : _COMP + 3, f],
    )


@jitable
def _loop_laws(lanes: Lanes, j: int, N: int) -> None:
    """The law of loop ``j`` for flights ``0 .. N - 1`` on its reference ``lanes.ref[j]``,
    across the flights (:func:`~rpfc.control.kernel.gain_law_column`)."""
    b = lanes.loops[j]
    rp, Kx, Kc, S = lanes.rp[j], lanes.Kx[j], lanes.Kc[j], lanes.S[j]
    Ks, AmI, Bm, ref = lanes.Ks[j], lanes.AmI[j], lanes.Bm[j], lanes.ref[j]
    sig, sxp, q, comp = b[_SIG : _SIG + 3], b[_SXP : _SXP + 3], b[_Q : _Q + 3], b[_COMP : _COMP + 3]
    hold, x, u0, u1 = b[_HOLD : _HOLD + 3], b[_LX : _LX + 6], b[_U0 : _U0 + 3], b[_U1 : _U1 + 3]
    u = b[_U : _U + 3]
    for f in range(N):
        gain_law_column(
            _M, _N, rp, Kx, Kc, S, Ks, AmI, Bm, sig, sxp, q, comp, hold, x, ref, u0, u1, u, f
        )


@jitable
def _loop_limit(lanes: Lanes, j: int, f: int, ins: RunInputs, r: int, k: int) -> None:
    """Input limits and anti-windup of loop ``j`` of flight ``f``, if it has them."""
    if ins.lim[r, j]:
        b = lanes.loops[j]
        gain_limit_into(
            ins.mode[r, j],
            ins.lower[r, j],
            ins.upper[r, j],
            ins.rate_dt[r, j],
            k > 0,
            b[_UPREV : _UPREV + 3, f],
            ins.Bm[r, j],
            b[_U : _U + 3, f],
            b[_Q : _Q + 3, f],
            b[_HOLD : _HOLD + 3, f],
        )


@jitable
def _loop_applied(lanes: Lanes, j: int, f: int, ins: RunInputs, r: int) -> None:
    """Tell limited loop ``j`` of flight ``f`` the input the cascade really applied."""
    if ins.lim[r, j]:
        b = lanes.loops[j]
        gain_applied_into(
            ins.mode[r, j],
            ins.Bm[r, j],
            b[_U : _U + 3, f],
            b[_APPL : _APPL + 3, f],
            b[_UPREV : _UPREV + 3, f],
            b[_Q : _Q + 3, f],
            b[_HOLD : _HOLD + 3, f],
        )


@jitable
def _stage_record(v: FloatArray, lanes: Lanes, f: int) -> None:
    """Copy the loops' recorded signals (u, u0, u1, sigma) of flight ``f`` into its row."""
    for j in range(2):
        base = _LT if j == 0 else _LR
        b = lanes.loops[j]
        for i in range(3):
            v[base + _U + i] = b[_U + i, f]
            v[base + _U0 + i] = b[_U0 + i, f]
            v[base + _U1 + i] = b[_U1 + i, f]
            v[base + _SIG + i] = b[_SIG + i, f]


def _start_py(
    lo: int,
    N: int,
    ins: RunInputs,
    outs: RunOutputs,
    ext: FlightExtras,
    work: FloatArray,
    alive: BoolArray,
    tilt_count: IntArray,
    lanes: Lanes,
) -> int:
    """Reset the outputs, the rows and the loops of flights ``lo .. lo + N - 1`` at their
    initial state; returns the most samples of the block."""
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
        for i in range(NX):
            lanes.x[i, f] = ins.x0[r, i]
    attitude_trig_lanes(lanes.x, lanes.xtrig, N)
    for f in range(N):
        r = lo + f
        v = work[f]
        v[_CTILT] = _measure(v, lanes, f, ext, 0)
        _reset_loop(lanes, 0, f, ins.S[r, 0])
        _reset_loop(lanes, 1, f, ins.S[r, 1])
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
    """Sample ``k`` of the block's flights up to the rotor commands. The laws run across
    the flights, in ``lanes`` (every flight, alive or not: the ended ones' values are
    never read); the rest per live flight."""
    if work.shape[1] != WORK_WIDTH or ins.Kx.shape[2] != _M or ins.Kx.shape[3] != _N:
        raise ValueError("compiled block: unexpected array shapes")  # sizes known past here
    ref = lanes.ref
    if k > 0:
        for f in range(N):
            if alive[f]:
                work[f, _CTILT] = _measure(work[f], lanes, f, ext, k)
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            t = k * ins.dt[r]
            command_sample_into(ins.cmd[r], t, v[_YC : _YC + 3])
            disturbance_input_into(ins.dist[r], t, v[_DK : _DK + ND])
            if ext.wind.shape[0] > 0:
                for i in range(3):
                    v[_DK + IN_INERTIAL_FORCE + i] += ext.wind[k, i]
            for i in range(3):
                ref[0, i, f] = v[_YC + i]
            if ext.zeta_c.shape[0] > 0:
                for i in range(3):
                    ext.zeta_c[k, i] = v[_YC + i]
    _loop_laws(lanes, 0, N)  # translational loop
    force = lanes.loops[0, _U : _U + 3]  # the attitude command's force: u or the applied
    if _LIMITS:
        force = lanes.loops[0, _APPL : _APPL + 3]
        for f in range(N):  # the loop's limits, the tilt limit and thrust cap
            if alive[f]:
                r = lo + f
                _loop_limit(lanes, 0, f, ins, r, k)
                if math.isfinite(ins.opts[r, OPT_MAX_TILT]):
                    opt = ins.opts[r]
                    limit_force_into(
                        lanes.loops[0, _U : _U + 3, f],
                        ins.pc[r],
                        opt[OPT_MAX_TILT],
                        opt[OPT_MIN_THRUST],
                        opt[OPT_MAX_THRUST],
                        force[:, f],
                    )
                    _loop_applied(lanes, 0, f, ins, r)
                else:
                    for i in range(3):
                        force[i, f] = lanes.loops[0, _U + i, f]
    eta = ref[1]  # the rotational loop's reference
    attitude_command_lanes(force, lanes.pc, eta, lanes.thrust, lanes.tmp, N)
    for f in range(N):
        if alive[f]:
            for i in range(3):
                work[f, _ETA + i] = eta[i, f]
    _loop_laws(lanes, 1, N)  # rotational loop
    ur = lanes.loops[1, _U : _U + 3]
    if _LIMITS:
        for f in range(N):  # the loop's limits
            if alive[f]:
                _loop_limit(lanes, 1, f, ins, lo + f, k)
    mixer_lanes(lanes.thrust, ur, lanes.pc, lanes.omega_c, lanes.clipped, N)
    for f in range(N):  # the mixer's priority (cascade limits), the rotor commands
        if alive[f]:
            r = lo + f
            oc = work[f, _OC : _OC + 4]
            if _LIMITS and math.isfinite(ins.opts[r, OPT_MAX_TILT]):
                ma = lanes.loops[1, _APPL : _APPL + 3, f]
                omin, omax = ins.opts[r, OPT_OMEGA_MIN], ins.opts[r, OPT_OMEGA_MAX]
                priority_mixer_into(lanes.thrust[f], ur[:, f], ins.pc[r], omin, omax, oc, ma)
                if gave_up(ur[:, f], ma):
                    outs.clipped[r] += 1
                _loop_applied(lanes, 1, f, ins, r)
            else:
                for i in range(4):
                    oc[i] = lanes.omega_c[i, f]
                if lanes.clipped[f]:
                    outs.clipped[r] += 1
    if ext.record.shape[0] > 0:  # a single flight with its record
        _stage_record(work[0], lanes, 0)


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
    flights ended. The plant is integrated across the flights, in ``lanes``."""
    if work.shape[1] != WORK_WIDTH or ins.pp.shape[1] != 9:
        raise ValueError("compiled block: unexpected array shapes")
    ended = 0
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
                queue[f, : depth[f]], k, v[_OC : _OC + 4], omin, omax, outs.sat[r], v[_W : _W + NW]
            )
            if k == ins.K[r] - 1:  # flown to the end
                alive[f] = False
                ended += 1
            else:
                for i in range(ND):
                    v[_W + W_DISTURBANCE + i] = v[_DK + i]
    # the plant from k to k + 1, across the flights (rpfc.quadrotor.integrators)
    x, w = lanes.x, lanes.w
    for f in range(N):
        for i in range(NX):
            x[i, f] = work[f, _X + i]
        for i in range(NW):
            w[i, f] = work[f, _W + i]
    step_lanes_trig(
        x, w, lanes.p, lanes.dt, lanes.rk4, lanes.k, lanes.tmp, lanes.trig, lanes.xtrig, N
    )
    attitude_trig_lanes(x, lanes.xtrig, N)  # those of x(k + 1), for the next sample
    for f in range(N):
        if alive[f]:
            for i in range(NX):
                work[f, _X + i] = x[i, f]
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
# The lanes' arrays never overlap: noalias lets LLVM vectorise the loops across flights
# (the plant's, the laws').
start = njit(_start_py, refcounts=False)
plant = njit(_plant_py, refcounts=False, noalias=True)
finish = njit(_finish_py, refcounts=False)
controls = njit(_controls_py, refcounts=False, noalias=True)
controls_free = njit(
    _controls_py, variant="free", constants={"_LIMITS": False}, refcounts=False, noalias=True
)
#: The parts with the vector special functions (rpfc._vecmath), by name.
VECTOR_PARTS = {
    "start": njit(_start_py, variant="vector", maths="vector", refcounts=False),
    "plant": njit(_plant_py, variant="vector", maths="vector", refcounts=False, noalias=True),
    "controls": njit(
        _controls_py, variant="vector", maths="vector", refcounts=False, noalias=True
    ),
    "controls_free": njit(
        _controls_py,
        variant="free_vector",
        constants={"_LIMITS": False},
        maths="vector",
        refcounts=False,
        noalias=True,
    ),
}


def plain_parts() -> dict[str, Callable[..., Any]]:
    """The parts as plain Python, under the names the block schedule calls them."""
    return {"start": _start_py, "_controls": _controls_py, "plant": _plant_py, "finish": _finish_py}
