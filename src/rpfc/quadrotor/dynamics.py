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

from rpfc._jit import jitable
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
    "STATE_SIZE",
    "controller_states_into",
    "euler_rates",
    "euler_rates_into",
    "hover_state",
    "quadrotor_derivative",
    "quadrotor_derivative_into",
    "rotation_body_to_inertial",
]

FloatArray = NDArray[np.float64]

STATE_SIZE = 16
INPUT_SIZE = 13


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

    The one implementation of eq. 64: the dynamics, the controller states of both
    engines and the batch kernel call it (the generated C of :mod:`rpfc.codegen` mirrors
    it in ``flight.c``).
    """
    out[i0] = P + sph * tth * Q + cph * tth * R
    out[i0 + 1] = cph * Q - sph * R
    out[i0 + 2] = (sph * Q + cph * R) / cth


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
    for i in range(6):
        xt[i] = x[i]
    phi, th = x[6], x[7]
    cph, sph = math.cos(phi), math.sin(phi)
    cth = math.cos(th)
    xr[0] = x[6]
    xr[1] = x[7]
    xr[2] = x[8]
    euler_rates_into(cph, sph, cth, math.tan(th), x[9], x[10], x[11], xr, 3)
    return cph * cth


@jitable
def quadrotor_derivative_into(x: FloatArray, w: FloatArray, p: FloatArray, dx: FloatArray) -> None:
    """Write the time derivative of the 16-state quadrotor into ``dx`` (eqs. 56-69).

    This is the one implementation of the physics: :func:`quadrotor_derivative` and the
    compiled engine both call it.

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
    mass, arm, cl, cd, tau, g = p[P_M], p[P_L], p[P_CL], p[P_CD], p[P_TAU], p[P_G]
    jxx, jyy, jzz = p[P_JXX], p[P_JYY], p[P_JZZ]
    phi, theta, psi = x[6], x[7], x[8]
    P, Q, R = x[9], x[10], x[11]
    o1s, o2s, o3s, o4s = x[12] * x[12], x[13] * x[13], x[14] * x[14], x[15] * x[15]

    # Body force: propellers (61) + disturbance; thrust along -z_body.
    fx = w[4]
    fy = w[5]
    fz = -cl * (o1s + o2s + o3s + o4s) + w[6]
    # Body moment (62) + disturbance.
    mx = arm * cl * (o4s - o2s) + w[7]
    my = arm * cl * (o1s - o3s) + w[8]
    mz = cd * (o1s - o2s + o3s - o4s) + w[9]

    cph, sph = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cps, sps = math.cos(psi), math.sin(psi)

    dx[0] = x[3]
    dx[1] = x[4]
    dx[2] = x[5]
    # zeta_dd = g e3 + R_t (F_p + F_d) / M   (67), plus an inertial-frame force
    dx[3] = (
        cps * cth * fx
        + (cps * sth * sph - sps * cph) * fy
        + (cps * sth * cph + sps * sph) * fz
        + w[10]
    ) / mass
    dx[4] = (
        sps * cth * fx
        + (sps * sth * sph + cps * cph) * fy
        + (sps * sth * cph - cps * sph) * fz
        + w[11]
    ) / mass
    dx[5] = g + (-sth * fx + cth * sph * fy + cth * cph * fz + w[12]) / mass
    # eta_dot = R_r(eta) Om   (64)
    euler_rates_into(cph, sph, cth, sth / cth, P, Q, R, dx, 6)
    # Om_dot = J^-1 ( -Om x (J Om) + M )   (56)
    dx[9] = ((jyy - jzz) * Q * R + mx) / jxx
    dx[10] = ((jzz - jxx) * R * P + my) / jyy
    dx[11] = ((jxx - jyy) * P * Q + mz) / jzz
    # Rotor lag (69)
    dx[12] = (w[0] - x[12]) / tau
    dx[13] = (w[1] - x[13]) / tau
    dx[14] = (w[2] - x[14]) / tau
    dx[15] = (w[3] - x[15]) / tau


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
    x[12:16] = params.hover_speed
    return x
