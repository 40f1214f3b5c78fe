"""The controls of a sample (part 2 of :mod:`rpfc.sim.sample`), across a block's flights.

The loops' laws, the attitude command and the mixer run in columns over the flights of
a block (:class:`~rpfc.sim.packing.Lanes`, flight index last), so their loops compile to
vector code; the rest (the loops' states, the command and disturbance samples, the limits)
per live flight. Each column function does, per flight, the arithmetic of the one-flight
function it mirrors (:func:`~rpfc.control.kernel.gain_law_column`,
:func:`attitude_command_lanes`, :func:`mixer_lanes`), so a flight's values do not depend
on the block it flies in.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable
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
    attitude_terms,
    mixer_into,
    rotor_speed,
    rotor_squares,
)
from rpfc.quadrotor.dynamics import (
    INPUT_SIZE,
    STATE_SIZE,
    controller_states_into,
    controller_states_trig_into,
)
from rpfc.quadrotor.limits import gave_up, limit_force_into, priority_mixer_into
from rpfc.quadrotor.params import P_CD, P_CL, P_G, P_L, P_M
from rpfc.sim.commands import command_sample_into
from rpfc.sim.disturbances import IN_INERTIAL_FORCE, disturbance_input_into
from rpfc.sim.layout import (
    LOOP_START,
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
    "attitude_command_lanes",
    "controls_sample",
    "measure",
    "mixer_lanes",
    "reset_loop",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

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
    attitude_terms,
    rotor_speed,
    rotor_squares,
    limit_force_into,
    priority_mixer_into,
    gave_up,
):
    jitable(_helper)  # inlined into the compiled parts

NX, ND = STATE_SIZE, INPUT_SIZE - W_DISTURBANCE
# Offsets in a flight's row (module-level integers: numba reads them as constants).
_X, _XM = WORK_START["x"], WORK_START["x_measured"]
_ETA, _YC, _OC, _DK = (WORK_START[n] for n in ("eta_c", "zeta_c", "omega_c", "d"))
_CTILT = WORK_START["ctilt"]
_LT, _LR = WORK_START["translational"], WORK_START["rotational"]  # the recorded signals
# Offsets in a loop's block (rpfc.sim.layout.LOOP_BLOCK; a column of Lanes.loops).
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
def measure(v: FloatArray, lanes: Lanes, f: int, ext: FlightExtras, k: int) -> float:
    """The loops' states of flight ``f`` (row ``v``) at sample ``k`` and cos of the true
    tilt: from the state the controllers measure (with noise) or the state itself (with
    the cos and sin of its angles that the plant's first stage uses, ``lanes.xtrig``)."""
    x = v[_X : _X + NX]
    if ext.noise.shape[0] == 0:
        lp, tr = lanes.loops, lanes.xtrig
        return controller_states_trig_into(
            x,
            tr[0, f],
            tr[1, f],
            tr[2, f],
            tr[3, f],
            lp[0, _LX : _LX + 6, f],
            lp[1, _LX : _LX + 6, f],
        )
    xm = v[_XM : _XM + NX]
    for i in range(NX):
        xm[i] = x[i] + ext.noise[k, i]
    _loop_states(lanes, f, xm)
    return math.cos(x[X_ANGLES]) * math.cos(x[X_ANGLES + 1])  # the metric: true state


@jitable
def reset_loop(lanes: Lanes, j: int, f: int, S: FloatArray) -> None:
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


@jitable
def attitude_command_lanes(
    f_u: FloatArray, p: FloatArray, eta_c: FloatArray, thrust: FloatArray, work: FloatArray, N: int
) -> None:
    """:func:`attitude_command_into` for flights ``0 .. N - 1`` (the columns of ``f_u``
    (3, N), ``p`` (9+, N), ``eta_c`` (3, N), ``thrust`` (N,); ``work`` (3, N)): the
    terms in one loop across the flights (vector code), the angles in another (the
    library's asin and atan are calls)."""
    for f in range(N):
        fz, Fz, s, ratio = attitude_terms(f_u[0, f], f_u[1, f], f_u[2, f], p[P_M, f], p[P_G, f])
        work[0, f], work[1, f], work[2, f] = fz, s, ratio
        thrust[f] = Fz
    for f in range(N):
        eta_c[0, f], eta_c[1, f] = attitude_angles(
            f_u[0, f], work[0, f], thrust[f], work[1, f], work[2, f]
        )
        eta_c[2, f] = 0.0  # Psi_c = 0 (85)


@jitable
def mixer_lanes(
    Fz: FloatArray,
    moment: FloatArray,
    p: FloatArray,
    omega_c: FloatArray,
    clipped: NDArray[np.bool_],
    N: int,
) -> None:
    """:func:`mixer_into` for flights ``0 .. N - 1`` (the columns of ``Fz`` (N,),
    ``moment`` (3, N), ``p`` (9+, N), ``omega_c`` (4, N); ``clipped`` (N,)), in one
    loop across the flights (vector code)."""
    for f in range(N):
        s0, s1, s2, s3 = rotor_squares(
            Fz[f], moment[0, f], moment[1, f], moment[2, f], p[P_CL, f], p[P_CD, f], p[P_L, f]
        )
        omega_c[0, f] = rotor_speed(s0)
        omega_c[1, f] = rotor_speed(s1)
        omega_c[2, f] = rotor_speed(s2)
        omega_c[3, f] = rotor_speed(s3)
        clipped[f] = (s0 < 0.0) | (s1 < 0.0) | (s2 < 0.0) | (s3 < 0.0)


def controls_sample(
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
                work[f, _CTILT] = measure(work[f], lanes, f, ext, k)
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
