"""Nonlinear 6-DOF quadrotor dynamics with first-order rotor lag (eqs. 56-69; docs/conventions.md).

Frames: the inertial frame is NED-like (z down, gravity ``+g e3``); the body frame is
forward-right-down and thrust acts along ``-z_body``. Euler angles ``eta = (Phi, Theta, Psi)``
in the Z-Y-X order. State vector (length 16)::

    0-2   zeta = (x, y, z)          inertial position, m
    3-5   zeta_dot                  inertial velocity, m/s
    6-8   eta  = (Phi, Theta, Psi)  Euler angles, rad
    9-11  Om   = (P, Q, R)          body rates, rad/s
    12-15 (O1, O2, O3, O4)          rotor speeds, rad/s

Input vector ``w`` (length 13), held over an integration step::

    0-3   rotor speed commands O_c1..O_c4, rad/s
    4-6   disturbance force F_d, N, BODY frame
    7-9   disturbance moment M_d, N m, BODY frame
    10-12 disturbance force, N, INERTIAL frame (e.g. wind; zero in the paper)

These functions use only scalar ``math`` and small arrays so that the compiled engine
can run exactly this code under numba.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable, vector_alternative
from rpfc.quadrotor.params import (
    P_CD,
    P_CL,
    P_G,
    P_JXX,
    P_JYY,
    P_JZZ,
    P_L,
    P_M,
    P_TAU,
    QuadrotorParams,
)

__all__ = [
    "INPUT_SIZE",
    "I_JXX",
    "I_JYY",
    "I_JZZ",
    "I_M",
    "I_TAU",
    "LANE_PARAMETERS",
    "ROTOR_SPEEDS",
    "STATE_SIZE",
    "attitude_trig_into",
    "attitude_trig_lanes",
    "beyond_sin_cos",
    "controller_states_into",
    "controller_states_of_trig",
    "derivative_column",
    "derivative_columns",
    "derivative_lanes",
    "euler_rates",
    "euler_rates_into",
    "euler_rates_of",
    "hover_state",
    "lane_parameters_into",
    "quadrotor_derivative",
    "quadrotor_derivative_into",
    "quotient",
    "rotation_body_to_inertial",
    "sin_cos",
    "sin_cos_any",
    "tangent",
]

FloatArray = NDArray[np.float64]

STATE_SIZE = 16
INPUT_SIZE = 13
#: Where the rotor speeds Omega_1..4 (rad/s) are in the state.
ROTOR_SPEEDS = slice(12, 16)


def rotation_body_to_inertial(phi: float, theta: float, psi: float) -> FloatArray:
    """``R_t(eta)``, body -> inertial (eq. 63).

    Parameters
    ----------
    phi, theta, psi : float
        Roll, pitch and yaw (Z-Y-X Euler angles), rad.

    Returns
    -------
    ndarray, shape (3, 3)
        The rotation matrix (orthonormal).

    Examples
    --------
    >>> R = rotation_body_to_inertial(0.1, 0.2, 0.3)
    >>> bool(np.allclose(R @ R.T, np.eye(3)))
    True
    """
    cph, sph = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cps, sps = math.cos(psi), math.sin(psi)
    R = np.empty((3, 3))
    R[0, 0] = cps * cth
    R[0, 1] = cps * sth * sph - sps * cph
    R[0, 2] = cps * sth * cph + sps * sph
    R[1, 0] = sps * cth
    R[1, 1] = sps * sth * sph + cps * cph
    R[1, 2] = sps * sth * cph - cps * sph
    R[2, 0] = -sth
    R[2, 1] = cth * sph
    R[2, 2] = cth * cph
    return R


@jitable
def euler_rates_into(
    cph: float,
    sph: float,
    cth: float,
    tth: float,
    P: float,
    Q: float,
    R: float,
    out: FloatArray,
    i0: int,
) -> None:
    """``eta_dot = R_r(eta) Om`` (eq. 64) into ``out[i0:i0 + 3]``, from cos/sin of Phi and
    cos/tan of Theta; singular at ``Theta = +-90 deg``.

    The controller states of the engines call it (the generated C of :mod:`rpfc.codegen`
    mirrors it in ``flight.c``); eq. 64 itself is :func:`euler_rates_of`.
    """
    out[i0], out[i0 + 1], out[i0 + 2] = euler_rates_of(cph, sph, cth, tth, P, Q, R)


@jitable
def euler_rates_of(
    cph: float, sph: float, cth: float, tth: float, P: float, Q: float, R: float
) -> tuple[float, float, float]:
    """``eta_dot = R_r(eta) Om`` (eq. 64) from cos/sin of Phi and cos/tan of Theta; the
    one implementation of eq. 64 (the dynamics and :func:`euler_rates_into` call it)."""
    return P + sph * tth * Q + cph * tth * R, cph * Q - sph * R, (sph * Q + cph * R) / cth


def euler_rates(phi: float, theta: float, omega: FloatArray) -> FloatArray:
    """``eta_dot = R_r(eta) Om`` (eq. 64); singular at ``Theta = +-90 deg``.

    Parameters
    ----------
    phi, theta : float
        Roll and pitch, rad.
    omega : ndarray, shape (3,)
        Body rates (p, q, r), rad/s.

    Returns
    -------
    ndarray, shape (3,)
        The Euler-angle rates (Phi_dot, Theta_dot, Psi_dot), rad/s.

    Examples
    --------
    >>> euler_rates(0.0, 0.0, np.array([0.1, 0.2, 0.3])).tolist()
    [0.1, 0.2, 0.3]
    """
    out = np.empty(3)
    euler_rates_into(
        math.cos(phi),
        math.sin(phi),
        math.cos(theta),
        math.tan(theta),
        omega[0],
        omega[1],
        omega[2],
        out,
        0,
    )
    return out


@jitable
def controller_states_into(x: FloatArray, xt: FloatArray, xr: FloatArray) -> float:
    """The loops' states from the vehicle state: ``x_t = [zeta; zeta_dot]`` and
    ``x_r = [eta; R_r(eta) Om]`` (eq. 64), written into ``xt`` and ``xr`` (6 each).

    Returns cos(Phi) cos(Theta), the cosine of the tilt (for the max-tilt metric).

    Examples
    --------
    >>> xt, xr = np.empty(6), np.empty(6)
    >>> x = np.zeros(16); x[9:12] = (0.1, 0.2, 0.3)
    >>> controller_states_into(x, xt, xr), xr.tolist()
    (1.0, [0.0, 0.0, 0.0, 0.1, 0.2, 0.3])
    """
    sph, cph = sin_cos_any(x[6])
    sth, cth = sin_cos_any(x[7])
    return controller_states_of_trig(x, cph, sph, cth, sth, xt, xr)


@jitable
def controller_states_of_trig(
    x: FloatArray, cph: float, sph: float, cth: float, sth: float, xt: FloatArray, xr: FloatArray
) -> float:
    """:func:`controller_states_into` given cos and sin of Phi and Theta (the plant's,
    :func:`attitude_trig_into`); returns cos(Phi) cos(Theta)."""
    for i in range(6):
        xt[i] = x[i]
    xr[0] = x[6]
    xr[1] = x[7]
    xr[2] = x[8]
    euler_rates_into(cph, sph, cth, tangent(x[7], sth, cth), x[9], x[10], x[11], xr, 3)
    return cph * cth


#: Rows of the parameters of a block's flights (``p`` of :func:`derivative_lanes`): the
#: vehicle vector (``P_*``), then the reciprocals of the mass, the three moments of inertia
#: and the rotor time constant, which the vector maths multiply by (:func:`quotient`).
I_M, I_JXX, I_JYY, I_JZZ, I_TAU = 9, 10, 11, 12, 13
LANE_PARAMETERS = 14


@jitable
def lane_parameters_into(pp: FloatArray, out: FloatArray, f: int) -> None:
    """Column ``f`` of a block's parameters (:data:`LANE_PARAMETERS` rows) from the vehicle
    vector ``pp`` (:meth:`QuadrotorParams.as_vector`)."""
    for i in range(pp.shape[0]):
        out[i, f] = pp[i]
    out[I_M, f] = 1.0 / pp[P_M]
    out[I_JXX, f] = 1.0 / pp[P_JXX]
    out[I_JYY, f] = 1.0 / pp[P_JYY]
    out[I_JZZ, f] = 1.0 / pp[P_JZZ]
    out[I_TAU, f] = 1.0 / pp[P_TAU]


@vector_alternative("times_reciprocal")
def quotient(a: float, b: float, inv_b: float) -> float:
    """``a / b``; the vector maths multiply by the reciprocal ``inv_b`` computed once per
    block instead (a division costs several products): at most 1 ulp from the quotient
    in 4e6 random pairs, 2 in theory."""
    return a / b


@vector_alternative("sincos_any")
def sin_cos_any(a: float) -> tuple[float, float]:
    """``(sin a, cos a)`` for any ``a``; the vector maths compute both from one reduction
    (the library's beyond 1e5)."""
    return math.sin(a), math.cos(a)


@vector_alternative("tan_of")
def tangent(a: float, s: float, c: float) -> float:
    """``tan a`` from the library; the vector maths divide ``s = sin a`` by ``c = cos a``
    instead (at most 2 ulp from the quotient of the two)."""
    return math.tan(a)


@vector_alternative("sincos")
def sin_cos(a: float) -> tuple[float, float]:
    """``(sin a, cos a)``; the vector maths (:mod:`rpfc._vecmath`) compute both from one
    argument reduction, for ``|a| < 1e5`` (:func:`beyond_sin_cos` says where not)."""
    return math.sin(a), math.cos(a)


@vector_alternative("beyond_sincos")
def beyond_sin_cos(a: float) -> bool:
    """True where :func:`sin_cos` is not the library's sin and cos of ``a``, which are then
    taken instead: never with the library (so compiled, the check and its loop go); with
    the vector maths ``|a| >= 1e5``, inf and NaN."""
    return False


@jitable
def attitude_trig_lanes(x: FloatArray, trig: FloatArray, N: int) -> None:
    """cos and sin of the Euler angles of flights ``0 .. N - 1`` (the columns of ``x``,
    shape (16, N)): ``trig[2 i, f], trig[2 i + 1, f] = cos, sin of x[6 + i, f]``."""
    for f in range(N):  # vectorised across the flights with the vector maths
        for i in range(3):
            s, c = sin_cos(x[6 + i, f])
            trig[2 * i, f] = c
            trig[2 * i + 1, f] = s
    for f in range(N):  # large, inf or NaN angles: the library (never in a sane flight)
        for i in range(3):
            a = x[6 + i, f]
            if beyond_sin_cos(a):
                trig[2 * i, f] = math.cos(a)
                trig[2 * i + 1, f] = math.sin(a)


@jitable
def attitude_trig_into(x: FloatArray, trig: FloatArray) -> None:
    """:func:`attitude_trig_lanes` for one state ``x`` (16,): ``trig`` (6,) the same
    values."""
    for i in range(3):
        a = x[6 + i]
        s, c = sin_cos(a)
        if beyond_sin_cos(a):
            s, c = math.sin(a), math.cos(a)
        trig[2 * i] = c
        trig[2 * i + 1] = s


@jitable
def derivative_column(
    x: FloatArray, w: FloatArray, p: FloatArray, trig: FloatArray, dx: FloatArray, f: int
) -> None:
    """The time derivative of flight ``f`` (column ``f`` of each array) from its state,
    input, parameters and the cos/sin of its Euler angles (:func:`attitude_trig_lanes`):
    eqs. 56-69, the one implementation of the physics."""
    mass, arm, cl, cd, tau, g = p[P_M, f], p[P_L, f], p[P_CL, f], p[P_CD, f], p[P_TAU, f], p[P_G, f]
    jxx, jyy, jzz = p[P_JXX, f], p[P_JYY, f], p[P_JZZ, f]
    P, Q, R = x[9, f], x[10, f], x[11, f]
    o1s, o2s = x[12, f] * x[12, f], x[13, f] * x[13, f]
    o3s, o4s = x[14, f] * x[14, f], x[15, f] * x[15, f]

    # Body force: propellers (61) + disturbance; thrust along -z_body.
    fx = w[4, f]
    fy = w[5, f]
    fz = -cl * (o1s + o2s + o3s + o4s) + w[6, f]
    # Body moment (62) + disturbance.
    mx = arm * cl * (o4s - o2s) + w[7, f]
    my = arm * cl * (o1s - o3s) + w[8, f]
    mz = cd * (o1s - o2s + o3s - o4s) + w[9, f]

    cph, sph = trig[0, f], trig[1, f]
    cth, sth = trig[2, f], trig[3, f]
    cps, sps = trig[4, f], trig[5, f]

    dx[0, f] = x[3, f]
    dx[1, f] = x[4, f]
    dx[2, f] = x[5, f]
    # zeta_dd = g e3 + R_t (F_p + F_d) / M   (67), plus an inertial-frame force
    dx[3, f] = quotient(
        cps * cth * fx
        + (cps * sth * sph - sps * cph) * fy
        + (cps * sth * cph + sps * sph) * fz
        + w[10, f],
        mass,
        p[I_M, f],
    )
    dx[4, f] = quotient(
        sps * cth * fx
        + (sps * sth * sph + cps * cph) * fy
        + (sps * sth * cph - cps * sph) * fz
        + w[11, f],
        mass,
        p[I_M, f],
    )
    dx[5, f] = g + quotient(-sth * fx + cth * sph * fy + cth * cph * fz + w[12, f], mass, p[I_M, f])
    # eta_dot = R_r(eta) Om   (64)
    dx[6, f], dx[7, f], dx[8, f] = euler_rates_of(cph, sph, cth, sth / cth, P, Q, R)
    # Om_dot = J^-1 ( -Om x (J Om) + M )   (56)
    dx[9, f] = quotient((jyy - jzz) * Q * R + mx, jxx, p[I_JXX, f])
    dx[10, f] = quotient((jzz - jxx) * R * P + my, jyy, p[I_JYY, f])
    dx[11, f] = quotient((jxx - jyy) * P * Q + mz, jzz, p[I_JZZ, f])
    # Rotor lag (69)
    for i in range(4):
        dx[12 + i, f] = quotient(w[i, f] - x[12 + i, f], tau, p[I_TAU, f])


@jitable
def derivative_lanes(
    x: FloatArray, w: FloatArray, p: FloatArray, trig: FloatArray, dx: FloatArray, N: int
) -> None:
    """The time derivatives of flights ``0 .. N - 1``, one per column (structure of
    arrays: ``x``, ``dx`` (16, N), ``w`` (13, N), ``trig`` (6, N) work;
    ``p`` (:data:`LANE_PARAMETERS`, N) from :func:`lane_parameters_into`;
    the flight index is innermost and contiguous, so the compiled loop is vectorised
    across the flights."""
    attitude_trig_lanes(x, trig, N)
    derivative_columns(x, w, p, trig, dx, N)


@jitable
def derivative_columns(
    x: FloatArray, w: FloatArray, p: FloatArray, trig: FloatArray, dx: FloatArray, N: int
) -> None:
    """:func:`derivative_lanes` with ``trig`` given (cos and sin of the Euler angles of
    ``x``, :func:`attitude_trig_lanes`)."""
    for f in range(N):
        derivative_column(x, w, p, trig, dx, f)


def quadrotor_derivative_into(x: FloatArray, w: FloatArray, p: FloatArray, dx: FloatArray) -> None:
    """Write the time derivative of the 16-state quadrotor into ``dx`` (eqs. 56-69):
    :func:`derivative_lanes` on one flight.

    Parameters
    ----------
    x : ndarray, shape (16,)
        State (see the module docstring).
    w : ndarray, shape (13,)
        Rotor speed commands, body disturbance force and moment, inertial force.
    p : ndarray, shape (9,)
        Packed parameters, :meth:`QuadrotorParams.as_vector`.
    dx : ndarray, shape (16,)
        Output.

    Examples
    --------
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> dx = np.empty(16)
    >>> quadrotor_derivative_into(np.zeros(16), np.zeros(13), QuadrotorParams().as_vector(), dx)
    >>> float(dx[5])
    9.80665
    """
    lane = np.empty((LANE_PARAMETERS, 1))
    lane_parameters_into(p, lane, 0)
    derivative_lanes(x[:, None], w[:, None], lane, np.empty((6, 1)), dx[:, None], 1)


def quadrotor_derivative(x: FloatArray, w: FloatArray, p: FloatArray) -> FloatArray:
    """Time derivative of the 16-state quadrotor (eqs. 56, 61-64, 67, 69).

    Parameters
    ----------
    x : ndarray, shape (16,)
        State (see the module docstring).
    w : ndarray, shape (13,)
        Rotor speed commands, body disturbance force and moment, inertial force.
    p : ndarray, shape (9,)
        Packed parameters, :meth:`QuadrotorParams.as_vector`.

    Returns
    -------
    ndarray, shape (16,)

    Examples
    --------
    At hover the derivative vanishes:

    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> par = QuadrotorParams()
    >>> x = hover_state(par)
    >>> w = np.concatenate([x[12:], np.zeros(9)])
    >>> bool(np.allclose(quadrotor_derivative(x, w, par.as_vector()), 0.0, atol=1e-12))
    True
    """
    dx = np.empty(16)
    quadrotor_derivative_into(x, w, p, dx)
    return dx


def hover_state(params: QuadrotorParams, position: FloatArray | None = None) -> FloatArray:
    """Hover at rest: zero velocity, attitude and rates, every rotor at the hover speed.

    Parameters
    ----------
    params : QuadrotorParams
        The vehicle (its hover speed sqrt(M g / (4 C_L)), rad/s).
    position : ndarray, shape (3,), optional
        The position held, m (NED); default the origin.

    Returns
    -------
    ndarray, shape (16,)
        The state (layout of :mod:`rpfc.quadrotor.dynamics`).

    Examples
    --------
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> hover_state(QuadrotorParams())[12:].round(2).tolist()
    [495.14, 495.14, 495.14, 495.14]
    """
    x = np.zeros(STATE_SIZE)
    if position is not None:
        x[0:3] = position
    x[ROTOR_SPEEDS] = params.hover_speed
    return x
