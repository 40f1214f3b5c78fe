"""One sample of a lockstep block (:mod:`rpfc.sim.lockstep`): the controls and the plant
of every flight of the block, part by part.

Each part loops over the block's flights and calls, on the flight's row of work memory,
the same per-sample function as the per-flight kernel (:func:`rpfc.sim.compiled._fly_py`),
in the same order: the results are the same numbers. A flight's row holds all its work
arrays at the constant offsets below, so every address of its step is one base pointer
plus a constant.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import njit
from rpfc.quadrotor.dynamics import (
    STATE_SIZE,
    controller_states_into,
    quadrotor_derivative_into,
)
from rpfc.quadrotor.integrators import rk4_combine_into, stage_into
from rpfc.sim._inlined import EULER, RK4
from rpfc.sim._inlined import applied as _applied
from rpfc.sim._inlined import attitude as _attitude
from rpfc.sim._inlined import gave_up as _gave_up
from rpfc.sim._inlined import law as _law
from rpfc.sim._inlined import limit as _limit
from rpfc.sim._inlined import limit_force as _limit_force
from rpfc.sim._inlined import mixer as _mixer
from rpfc.sim._inlined import priority_mixer as _priority_mixer
from rpfc.sim.commands import command_sample_into
from rpfc.sim.disturbances import DISTURBANCE_INPUT_WIDTH, disturbance_input_into
from rpfc.sim.harness import actuate_into, metrics_sample_into, status_code, tilt_count_after
from rpfc.sim.layout import (
    OPT_MAX_THRUST,
    OPT_MAX_TILT,
    OPT_MIN_THRUST,
    OPT_OMEGA_MAX,
    OPT_OMEGA_MIN,
)

__all__ = ["BLOCK", "LOOP_CARRIED", "WORK_ROW", "WORK_WIDTH", "controls", "controls_free", "plant"]

FloatArray = NDArray[np.float64]

#: The carried arrays of each loop's law and limits (3 values each, per loop t and r).
LOOP_CARRIED = (
    "sigma", "Sx_prev", "q", "comp", "hold", "u_prev", "applied", "u", "u0", "u1",
)  # fmt: skip

#: Flights per block (one thread flies a block in lockstep).
BLOCK = 64


#: One flight's work memory, one row of the block's ``work`` array (every address of a
#: flight's step is then one base pointer plus a constant): (name, width) of its parts.
WORK_ROW: tuple[tuple[str, int], ...] = (
    ("x", STATE_SIZE),  # state
    ("w", STATE_SIZE),  # plant input (INPUT_SIZE used)
    *((stage, STATE_SIZE) for stage in ("k1", "k2", "k3", "k4", "tmp")),  # RK4 stages
    ("xt", 6),  # the loops' states
    ("xr", 6),
    *((f"{name}_{loop}", 3) for name in LOOP_CARRIED for loop in "tr"),
    ("eta_c", 3),
    ("zeta_c", 3),
    ("omega_c", 4),
    ("d", DISTURBANCE_INPUT_WIDTH),  # disturbance inputs of the sample
    ("Fz", 1),
    ("ctilt", 1),  # cos tilt, and its least value over the flight
    ("min_ctilt", 1),
)
_START = dict(
    zip(
        (n for n, _ in WORK_ROW),
        itertools.accumulate((w for _, w in WORK_ROW), initial=0),
        strict=False,
    )
)
#: Width of a flight's row, rounded up to 8 doubles (rows start on cache lines).
WORK_WIDTH: int = -(-sum(w for _, w in WORK_ROW) // 8) * 8
# The offsets as module-level integers (numba reads them as compile-time constants).
_X, _W = _START["x"], _START["w"]
_K1, _K2, _K3, _K4, _TMP = (_START[n] for n in ("k1", "k2", "k3", "k4", "tmp"))
_XT, _XR = _START["xt"], _START["xr"]
_ST, _SR = _START["sigma_t"], _START["sigma_r"]  # sigma
_XPT, _XPR = _START["Sx_prev_t"], _START["Sx_prev_r"]  # S x(k-1)
_RT, _RR = _START["q_t"], _START["q_r"]  # q(k-1)
_CT, _CR = _START["comp_t"], _START["comp_r"]  # Kahan compensation
_HT, _HR = _START["hold_t"], _START["hold_r"]  # sigma held ("conditional")
_PT, _PR = _START["u_prev_t"], _START["u_prev_r"]  # input applied at the last step
_FA, _MA = _START["applied_t"], _START["applied_r"]  # force and moment applied
_UT, _UR = _START["u_t"], _START["u_r"]
_U0T, _U0R = _START["u0_t"], _START["u0_r"]
_U1T, _U1R = _START["u1_t"], _START["u1_r"]
_ETA, _YC, _OC, _DK = _START["eta_c"], _START["zeta_c"], _START["omega_c"], _START["d"]
_FZ, _CTILT, _MINCT = _START["Fz"], _START["ctilt"], _START["min_ctilt"]


def _check_shapes_py(
    work: FloatArray,
    Kx: FloatArray,
    Kc: FloatArray,
    S: FloatArray,
    Ks: FloatArray,
    AmI: FloatArray,
    Bm: FloatArray,
) -> None:
    """Past this check (inlined) LLVM knows every size as a constant and unrolls the
    loops of the per-sample functions."""
    if (
        work.shape[1] != WORK_WIDTH
        or Kx.shape[2] != 3
        or Kx.shape[3] != 6
        or Kc.shape[3] != 3
        or S.shape[3] != 6
        or Ks.shape[3] != 3
        or AmI.shape[3] != 6
        or Bm.shape[3] != 3
    ):
        raise ValueError("lockstep block: unexpected array shapes")


def _controls_py(
    lo: int,
    N: int,
    k: int,
    alive: NDArray[np.bool_],
    work: FloatArray,
    cmd: FloatArray,
    dist: FloatArray,
    dt: FloatArray,
    pc: FloatArray,
    rp: NDArray[np.bool_],
    Kx: FloatArray,
    Kc: FloatArray,
    S: FloatArray,
    Ks: FloatArray,
    AmI: FloatArray,
    Bm: FloatArray,
    lim: NDArray[np.bool_],
    mode: NDArray[np.int64],
    lower: FloatArray,
    upper: FloatArray,
    rate_dt: FloatArray,
    opts: FloatArray,
    clipped: NDArray[np.int64],
) -> None:
    """Sample ``k`` of the block's flights up to the rotor commands: the loops' states,
    the command and the disturbance, each loop's law and limits, the attitude command
    and the mixer (:func:`~rpfc.sim.compiled._fly_py`, in the same order)."""
    _check_shapes(work, Kx, Kc, S, Ks, AmI, Bm)
    if k > 0:
        for f in range(N):
            if alive[f]:
                v = work[f]
                v[_CTILT] = controller_states_into(
                    v[_X : _X + 16], v[_XT : _XT + 6], v[_XR : _XR + 6]
                )
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            t = k * dt[r]
            command_sample_into(cmd[r], t, v[_YC : _YC + 3])
            disturbance_input_into(dist[r], t, v[_DK : _DK + DISTURBANCE_INPUT_WIDTH])
    # translational loop and the attitude command
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            _law(
                rp[r, 0],
                Kx[r, 0],
                Kc[r, 0],
                S[r, 0],
                Ks[r, 0],
                AmI[r, 0],
                Bm[r, 0],
                v[_ST : _ST + 3],
                v[_XPT : _XPT + 3],
                v[_RT : _RT + 3],
                v[_CT : _CT + 3],
                v[_HT : _HT + 3],
                v[_XT : _XT + 6],
                v[_YC : _YC + 3],
                v[_U0T : _U0T + 3],
                v[_U1T : _U1T + 3],
                v[_UT : _UT + 3],
            )
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            ut, eta_c = v[_UT : _UT + 3], v[_ETA : _ETA + 3]
            if _LIMITS:  # a compile-time constant: off in the variant without limits
                fa, pt, rt, ht = (
                    v[_FA : _FA + 3],
                    v[_PT : _PT + 3],
                    v[_RT : _RT + 3],
                    v[_HT : _HT + 3],
                )
                if lim[r, 0]:
                    _limit(
                        mode[r, 0],
                        lower[r, 0],
                        upper[r, 0],
                        rate_dt[r, 0],
                        k > 0,
                        pt,
                        Bm[r, 0],
                        ut,
                        rt,
                        ht,
                    )
                if math.isfinite(opts[r, OPT_MAX_TILT]):  # tilt limit and thrust cap
                    _limit_force(
                        ut,
                        pc[r],
                        opts[r, OPT_MAX_TILT],
                        opts[r, OPT_MIN_THRUST],
                        opts[r, OPT_MAX_THRUST],
                        fa,
                    )
                    if lim[r, 0]:
                        _applied(mode[r, 0], Bm[r, 0], ut, fa, pt, rt, ht)
                    v[_FZ] = _attitude(fa, pc[r], eta_c)
                else:
                    v[_FZ] = _attitude(ut, pc[r], eta_c)
            else:
                v[_FZ] = _attitude(ut, pc[r], eta_c)
    # rotational loop and the mixer
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            _law(
                rp[r, 1],
                Kx[r, 1],
                Kc[r, 1],
                S[r, 1],
                Ks[r, 1],
                AmI[r, 1],
                Bm[r, 1],
                v[_SR : _SR + 3],
                v[_XPR : _XPR + 3],
                v[_RR : _RR + 3],
                v[_CR : _CR + 3],
                v[_HR : _HR + 3],
                v[_XR : _XR + 6],
                v[_ETA : _ETA + 3],
                v[_U0R : _U0R + 3],
                v[_U1R : _U1R + 3],
                v[_UR : _UR + 3],
            )
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            ur, oc = v[_UR : _UR + 3], v[_OC : _OC + 4]
            omin, omax = opts[r, OPT_OMEGA_MIN], opts[r, OPT_OMEGA_MAX]
            if _LIMITS:
                ma, pr, rr, hr = (
                    v[_MA : _MA + 3],
                    v[_PR : _PR + 3],
                    v[_RR : _RR + 3],
                    v[_HR : _HR + 3],
                )
                if lim[r, 1]:
                    _limit(
                        mode[r, 1],
                        lower[r, 1],
                        upper[r, 1],
                        rate_dt[r, 1],
                        k > 0,
                        pr,
                        Bm[r, 1],
                        ur,
                        rr,
                        hr,
                    )
                if math.isfinite(opts[r, OPT_MAX_TILT]):  # mixer priority
                    _priority_mixer(v[_FZ], ur, pc[r], omin, omax, oc, ma)
                    if _gave_up(ur, ma):
                        clipped[r] += 1
                    if lim[r, 1]:
                        _applied(mode[r, 1], Bm[r, 1], ur, ma, pr, rr, hr)
                elif _mixer(v[_FZ], ur, pc[r], oc):
                    clipped[r] += 1
            elif _mixer(v[_FZ], ur, pc[r], oc):
                clipped[r] += 1


def _plant_py(
    lo: int,
    N: int,
    k: int,
    alive: NDArray[np.bool_],
    work: FloatArray,
    K: NDArray[np.int64],
    integ: NDArray[np.int64],
    pp: FloatArray,
    dt: FloatArray,
    opts: FloatArray,
    metrics: FloatArray,
    sat: FloatArray,
    status: NDArray[np.int64],
    step: NDArray[np.int64],
    queue: FloatArray,
    depth: NDArray[np.int64],
    tilt_count: NDArray[np.int64],
) -> int:
    """The metrics of sample ``k``, the actuators and the plant from ``k`` to ``k + 1``
    for the block's flights, then the checks; returns how many flights ended."""
    if work.shape[1] != WORK_WIDTH or pp.shape[1] != 9:
        raise ValueError("lockstep block: unexpected array shapes")
    ended = 0
    # metrics of sample k, then the actuators
    for f in range(N):
        if alive[f]:
            r = lo + f
            v = work[f]
            metrics_sample_into(metrics[r], v[_YC : _YC + 3], v[_ETA : _ETA + 3], v[_X : _X + 16])
            if v[_CTILT] < v[_MINCT]:
                v[_MINCT] = v[_CTILT]
            actuate_into(
                queue[f, : depth[f]],
                k,
                v[_OC : _OC + 4],
                opts[r, OPT_OMEGA_MIN],
                opts[r, OPT_OMEGA_MAX],
                sat[r],
                v[_W : _W + 16],
            )
            if k == K[r] - 1:  # flown to the end
                alive[f] = False
                ended += 1
            else:
                for i in range(DISTURBANCE_INPUT_WIDTH):
                    v[_W + 4 + i] = v[_DK + i]
    # the plant from k to k + 1: the stages of rk4_step_into / euler_step_into
    for f in range(N):
        if alive[f]:
            v = work[f]
            quadrotor_derivative_into(
                v[_X : _X + 16], v[_W : _W + 16], pp[lo + f], v[_K1 : _K1 + 16]
            )
    for f in range(N):
        if alive[f] and integ[lo + f] == EULER:
            v = work[f]
            stage_into(v[_X : _X + 16], dt[lo + f], v[_K1 : _K1 + 16], v[_X : _X + 16])
    for f in range(N):
        if alive[f] and integ[lo + f] == RK4:
            v = work[f]
            stage_into(v[_X : _X + 16], 0.5 * dt[lo + f], v[_K1 : _K1 + 16], v[_TMP : _TMP + 16])
            quadrotor_derivative_into(
                v[_TMP : _TMP + 16], v[_W : _W + 16], pp[lo + f], v[_K2 : _K2 + 16]
            )
    for f in range(N):
        if alive[f] and integ[lo + f] == RK4:
            v = work[f]
            stage_into(v[_X : _X + 16], 0.5 * dt[lo + f], v[_K2 : _K2 + 16], v[_TMP : _TMP + 16])
            quadrotor_derivative_into(
                v[_TMP : _TMP + 16], v[_W : _W + 16], pp[lo + f], v[_K3 : _K3 + 16]
            )
    for f in range(N):
        if alive[f] and integ[lo + f] == RK4:
            v = work[f]
            stage_into(v[_X : _X + 16], dt[lo + f], v[_K3 : _K3 + 16], v[_TMP : _TMP + 16])
            quadrotor_derivative_into(
                v[_TMP : _TMP + 16], v[_W : _W + 16], pp[lo + f], v[_K4 : _K4 + 16]
            )
    for f in range(N):
        if alive[f] and integ[lo + f] == RK4:
            v = work[f]
            rk4_combine_into(
                v[_X : _X + 16],
                dt[lo + f],
                v[_K1 : _K1 + 16],
                v[_K2 : _K2 + 16],
                v[_K3 : _K3 + 16],
                v[_K4 : _K4 + 16],
            )
    # the checks
    for f in range(N):
        if alive[f]:
            r = lo + f
            x = work[f, _X : _X + 16]
            tilt_count[f] = tilt_count_after(x, opts[r], tilt_count[f])
            code = status_code(x, opts[r], tilt_count[f])
            if code != 0:
                status[r] = code
                step[r] = k + 1
                alive[f] = False
                ended += 1
    return ended


#: Limits in the controls (a compile-time constant; False in their "free" variant).
_LIMITS = True
_check_shapes = njit(_check_shapes_py, inline=True)
# Compiled without reference counting (numba counts the references to every array view
# it creates, an atomic operation each): about 1.5x faster. The parts allocate nothing
# (the limit and priority-mixer functions work in their output arrays), so no part
# needs the counting.
plant = njit(_plant_py, refcounts=False)
controls = njit(_controls_py, refcounts=False)
controls_free = njit(_controls_py, variant="free", constants={"_LIMITS": False}, refcounts=False)
