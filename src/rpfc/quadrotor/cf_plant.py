"""First-principles rigid-body derivative of a Crazyflie, in rpfc's state convention.

What this plant has that the paper's (:mod:`rpfc.quadrotor.dynamics`) does not: the "x"
frame and its mixing matrix, thrust and drag torque as quadratic polynomials of the rotor
speed, linear body drag, the identified asymmetric rotor dynamics and the propellers'
gyroscopic and reaction torques. Same state and input layout as the paper plant
(docs/conventions.md: NED, FRD, Z-Y-X Euler angles, rad/s), so an engine can integrate
either; the rotors are numbered as the firmware's motors M1..M4
(:mod:`rpfc.quadrotor.cf_vehicles`).

Equations (body FLU quantities are turned into FRD with ``B = diag(1, -1, -1)``)::

    f_i   = k0 + k1 O_i + k2 O_i^2                    rotor thrust, N
    tau_i = m0 + m1 O_i + m2 O_i^2                    rotor drag torque, N m
    O_dot_i = c1 (O_ci - O_i) + c2 (O_ci^2 - O_i^2)   if O_ci > O_i, else c3, c4
    F_b   = (0, 0, -sum f) + D R^T v + F_d            body force, FRD
    tau_FLU = (l M0 . f + J_p w_y H,  l M1 . f - J_p w_x H,  M2 . tau + J_p H_dot)
    H     = M2 . O,  w_FLU = B Om                      rotor angular momentum / J_p
    M_b   = B tau_FLU + M_d
    zeta_dd = R F_b / m + g e3 + F_i / m
    Om_dot  = J^-1 (M_b - Om x J Om)

``H`` follows from the spins: a rotor's drag torque opposes its spin, so rotor i spins
about ``-M2_i z_FLU`` and the rotors' angular momentum is ``-J_p H z_FLU``; its reaction on
the body is ``-d/dt h - Om x h`` (a test checks that the total angular momentum is
conserved when no thrust or drag torque acts).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable
from rpfc.errors import ScenarioError
from rpfc.quadrotor.cf_vehicles import RPM, CrazyflieVehicle
from rpfc.quadrotor.dynamics import attitude_trig_lanes, euler_rates_into
from rpfc.quadrotor.integrators import RK4_STAGES, rk4_value, stage_value

__all__ = [
    "PARAMETER_SIZE",
    "crazyflie_derivative",
    "crazyflie_derivative_into",
    "crazyflie_hover_state",
    "crazyflie_lanes",
    "crazyflie_parameters",
    "xframe_mixer_into",
]

FloatArray = NDArray[np.float64]

# Packed parameter vector of :func:`crazyflie_derivative_into` (rad/s units).
(V_M, V_L, V_JXX, V_JYY, V_JZZ, V_G, V_K0, V_K1, V_K2, V_T0, V_T1, V_T2,
 V_C1, V_C2, V_C3, V_C4, V_DX, V_DY, V_DZ, V_JP, V_MIX) = range(21)  # fmt: skip
# After the mixing matrix's 12 entries, what the mixer (:func:`xframe_mixer_into`) reads:
# drag torque per newton of thrust at hover (m), rotor speed bounds (rad/s).
V_KAPPA, V_OMIN, V_OMAX = V_MIX + 12, V_MIX + 13, V_MIX + 14
#: Length of the packed parameter vector.
PARAMETER_SIZE = V_OMAX + 1


def crazyflie_parameters(vehicle: CrazyflieVehicle, *, prop_inertia: bool = True) -> FloatArray:
    """The packed parameter vector of ``vehicle``, rotor curves in rad/s.

    Parameters
    ----------
    vehicle : CrazyflieVehicle
    prop_inertia : bool
        False drops the propellers' gyroscopic and reaction torques (``J_p = 0``).

    Examples
    --------
    >>> from rpfc.quadrotor.cf_vehicles import vehicle
    >>> p = crazyflie_parameters(vehicle("cf2x_L250"))
    >>> p.shape, float(p[V_M])
    ((35,), 0.0319)
    """
    k0, k1, k2 = vehicle.rpm_to_thrust
    m0, m1, m2 = vehicle.rpm_to_torque
    c1, c2, c3, c4 = vehicle.rotor_dynamics
    p = np.empty(PARAMETER_SIZE)
    p[V_M], p[V_L], p[V_G] = vehicle.mass, vehicle.moment_arm, vehicle.gravity
    p[V_JXX], p[V_JYY], p[V_JZZ] = vehicle.inertia
    # n (RPM) = O / RPM: k1 n = (k1 / RPM) O, k2 n^2 = (k2 / RPM^2) O^2
    p[V_K0], p[V_K1], p[V_K2] = k0, k1 / RPM, k2 / RPM**2
    p[V_T0], p[V_T1], p[V_T2] = m0, m1 / RPM, m2 / RPM**2
    # O_dot = RPM n_dot: c1 keeps its unit (1/s), c2 n^2 terms gain 1 / RPM
    p[V_C1], p[V_C2], p[V_C3], p[V_C4] = c1, c2 / RPM, c3, c4 / RPM
    p[V_DX], p[V_DY], p[V_DZ] = vehicle.drag
    p[V_JP] = vehicle.prop_inertia if prop_inertia else 0.0
    p[V_MIX : V_MIX + 12] = np.asarray(vehicle.mixing_matrix, dtype=float).reshape(12)
    try:
        hover = vehicle.hover_speed
        p[V_KAPPA] = _polynomial(p, V_T0, hover) / _polynomial(p, V_K0, hover)
        p[V_OMIN], p[V_OMAX] = vehicle.speed_min, vehicle.speed_max
    except ScenarioError:  # a thrust curve without an inverse: no mixer, the plant flies
        p[V_KAPPA] = p[V_OMIN] = p[V_OMAX] = math.nan
    return p


def _polynomial(p: FloatArray, at: int, o: float) -> float:
    return float(p[at] + p[at + 1] * o + p[at + 2] * o * o)


@jitable
def crazyflie_derivative_into(x: FloatArray, w: FloatArray, p: FloatArray, dx: FloatArray) -> None:
    """Write the time derivative of the 16-state Crazyflie into ``dx`` (module docstring).

    Parameters
    ----------
    x : ndarray, shape (16,)
        rpfc's state (docs/conventions.md), rotors in firmware order M1..M4, rad/s.
    w : ndarray, shape (13,)
        Rotor speed commands (rad/s), body disturbance force (N) and moment (N m), FRD,
        inertial force (N), NED.
    p : ndarray, shape (32,)
        :func:`crazyflie_parameters`.
    dx : ndarray, shape (16,)
        Output.
    """
    phi, theta, psi = x[6], x[7], x[8]
    P, Q, R = x[9], x[10], x[11]
    cph, sph = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cps, sps = math.cos(psi), math.sin(psi)
    # R_t (eq. 63), body FRD -> NED
    r00, r01, r02 = cps * cth, cps * sth * sph - sps * cph, cps * sth * cph + sps * sph
    r10, r11, r12 = sps * cth, sps * sth * sph + cps * cph, sps * sth * cph - cps * sph
    r20, r21, r22 = -sth, cth * sph, cth * cph

    thrust = 0.0
    tx = 0.0  # l M0 . f   (FLU)
    ty = 0.0  # l M1 . f
    tz = 0.0  # M2 . tau
    h = 0.0  # M2 . O
    hdot = 0.0  # M2 . O_dot
    for i in range(4):
        o, oc = x[12 + i], w[i]
        f = p[V_K0] + p[V_K1] * o + p[V_K2] * o * o
        tau = p[V_T0] + p[V_T1] * o + p[V_T2] * o * o
        if oc > o:
            od = p[V_C1] * (oc - o) + p[V_C2] * (oc * oc - o * o)
        else:
            od = p[V_C3] * (oc - o) + p[V_C4] * (oc * oc - o * o)
        dx[12 + i] = od
        thrust += f
        tx += p[V_MIX + i] * f
        ty += p[V_MIX + 4 + i] * f
        tz += p[V_MIX + 8 + i] * tau
        h += p[V_MIX + 8 + i] * o
        hdot += p[V_MIX + 8 + i] * od

    # Body velocity R^T v and body force (FRD): thrust along -z, linear drag, disturbance.
    vx, vy, vz = x[3], x[4], x[5]
    ubx = r00 * vx + r10 * vy + r20 * vz
    uby = r01 * vx + r11 * vy + r21 * vz
    ubz = r02 * vx + r12 * vy + r22 * vz
    fx = p[V_DX] * ubx + w[4]
    fy = p[V_DY] * uby + w[5]
    fz = -thrust + p[V_DZ] * ubz + w[6]
    mass = p[V_M]
    dx[0] = vx
    dx[1] = vy
    dx[2] = vz
    dx[3] = (r00 * fx + r01 * fy + r02 * fz + w[10]) / mass
    dx[4] = (r10 * fx + r11 * fy + r12 * fz + w[11]) / mass
    dx[5] = p[V_G] + (r20 * fx + r21 * fy + r22 * fz + w[12]) / mass
    euler_rates_into(cph, sph, cth, sth / cth, P, Q, R, dx, 6)

    # Moments in FLU (w_FLU = (P, -Q, -R)), then FRD = B tau_FLU, plus the disturbance.
    jp, arm = p[V_JP], p[V_L]
    mx_flu = arm * tx + jp * (-Q) * h
    my_flu = arm * ty - jp * P * h
    mz_flu = tz + jp * hdot
    mx = mx_flu + w[7]
    my = -my_flu + w[8]
    mz = -mz_flu + w[9]
    jxx, jyy, jzz = p[V_JXX], p[V_JYY], p[V_JZZ]
    dx[9] = ((jyy - jzz) * Q * R + mx) / jxx
    dx[10] = ((jzz - jxx) * R * P + my) / jyy
    dx[11] = ((jxx - jyy) * P * Q + mz) / jzz


@jitable
def xframe_mixer_into(Fz: float, moment: FloatArray, p: FloatArray, omega_c: FloatArray) -> bool:
    """Rotor speed commands of the "x" frame into ``omega_c``; True if a rotor was clipped.

    The thrusts ``f`` solve ``sum f = F_z``, ``l M0 . f = M_x``, ``l M1 . f = -M_y``,
    ``kappa M2 . f = -M_z`` (the moment ``M`` in FRD, the mixing matrix's rows in FLU;
    ``kappa`` = :data:`V_KAPPA`, the drag torque per newton of thrust at hover, from the
    two polynomials). The rows of the mixing matrix and the row of ones are orthogonal
    with entries +-1, so ``f_i = (F_z + M0_i M_x / l - M1_i M_y / l - M2_i M_z / kappa) / 4``.
    Each rotor's speed is the larger root of its thrust polynomial, clipped to
    ``[V_OMIN, V_OMAX]`` (the speeds of the preset's thrust range); a NaN command gives
    NaN speeds (the flight's checks stop it as non-finite), as the paper's mixer.

    Parameters
    ----------
    Fz : float
        Total thrust, N.
    moment : ndarray, shape (3,)
        Body moment (M_x, M_y, M_z), N m, FRD.
    p : ndarray
        :func:`crazyflie_parameters`.
    omega_c : ndarray, shape (4,)
        Output, rad/s, rotors M1..M4.
    """
    arm, kappa = p[V_L], p[V_KAPPA]
    k0, k1, k2 = p[V_K0], p[V_K1], p[V_K2]
    omin, omax = p[V_OMIN], p[V_OMAX]
    mx, my, mz = moment[0] / arm, -moment[1] / arm, -moment[2] / kappa
    clipped = False
    for i in range(4):
        f = 0.25 * (Fz + p[V_MIX + i] * mx + p[V_MIX + 4 + i] * my + p[V_MIX + 8 + i] * mz)
        disc = k1 * k1 - 4.0 * k2 * (k0 - f)
        o = (-k1 + math.sqrt(disc)) / (2.0 * k2) if disc > 0.0 else -1.0
        if f != f:  # a NaN command stays one: the flight's checks report it
            o = f
        elif o < omin:
            o = omin
            clipped = True
        elif o > omax:
            o = omax
            clipped = True
        omega_c[i] = o
    return clipped


@jitable
def crazyflie_lanes(
    x: FloatArray,
    w: FloatArray,
    p: FloatArray,
    dt: FloatArray,
    rk4: NDArray[np.bool_],
    k: FloatArray,
    tmp: FloatArray,
    trig: FloatArray,
    N: int,
    trig_given: bool,
) -> None:
    """Advance flights ``0 .. N - 1`` of a block by one step (the signature of
    :func:`rpfc.quadrotor.integrators.step_lanes`, whose place it takes in the flight
    engines' Crazyflie plant), with ``p`` (:data:`PARAMETER_SIZE`, N) the columns of
    :func:`crazyflie_parameters`: RK4 where ``rk4[f]``, else explicit Euler, by the
    stage arithmetic of :mod:`rpfc.quadrotor.integrators`. On return ``trig`` holds the
    cos and sin of the new states' Euler angles, as after ``step_lanes`` (the loops'
    states read them); the derivative computes its own, so ``trig_given`` is unused."""
    k1, k2, k3, k4 = k[0], k[1], k[2], k[3]
    for f in range(N):
        xf, wf, pf, tf = x[:, f], w[:, f], p[:, f], tmp[:, f]
        crazyflie_derivative_into(xf, wf, pf, k1[:, f])
        if rk4[f]:
            for s in range(len(RK4_STAGES)):
                h = RK4_STAGES[s] * dt[f]
                ks = k[s]
                for i in range(xf.shape[0]):
                    tf[i] = stage_value(xf[i], h, ks[i, f])
                crazyflie_derivative_into(tf, wf, pf, k[s + 1][:, f])
            for i in range(xf.shape[0]):
                xf[i] = rk4_value(xf[i], dt[f], k1[i, f], k2[i, f], k3[i, f], k4[i, f])
        else:
            for i in range(xf.shape[0]):
                xf[i] = stage_value(xf[i], dt[f], k1[i, f])
    attitude_trig_lanes(x, trig, N)


def crazyflie_derivative(x: FloatArray, w: FloatArray, p: FloatArray) -> FloatArray:
    """Time derivative of the 16-state Crazyflie (:func:`crazyflie_derivative_into`).

    Examples
    --------
    At hover, rotors at the hover speed, the derivative vanishes:

    >>> from rpfc.quadrotor.cf_vehicles import vehicle
    >>> v = vehicle("cf21B_500")
    >>> x = crazyflie_hover_state(v)
    >>> w = np.concatenate([x[12:], np.zeros(9)])
    >>> bool(np.allclose(crazyflie_derivative(x, w, crazyflie_parameters(v)), 0.0, atol=1e-12))
    True
    """
    dx = np.empty(16)
    crazyflie_derivative_into(np.asarray(x, float), np.asarray(w, float), p, dx)
    return dx


def crazyflie_hover_state(
    vehicle: CrazyflieVehicle, position: FloatArray | None = None
) -> FloatArray:
    """At rest, level, every rotor at :attr:`CrazyflieVehicle.hover_speed` (rad/s)."""
    x = np.zeros(16)
    if position is not None:
        x[0:3] = position
    x[12:16] = vehicle.hover_speed
    return x
