"""Limits of the cascade (docs/guide/saturation.md): tilt limit and thrust cap on the
desired force, and a mixer that keeps thrust and roll/pitch before yaw.

Both functions are the one implementation the Python and compiled engines run. They act
only when a scenario sets ``[limits] max_tilt`` (off in the paper presets):

* :func:`limit_force_into` keeps the vertical component of ``f = f_u - M g e3`` (76)
  between the rotors' least thrust (they only push up: a downward demand would
  otherwise turn into an upward thrust of the same size in eqs. 82-84) and the thrust
  cap, then scales the horizontal part so that the thrust is tilted at
  most ``max_tilt`` from the vertical and its magnitude stays within the cap. With
  ``Psi = 0`` this bounds both |Phi_c| and |Theta_c| (83)-(84) by ``max_tilt``.
* :func:`priority_mixer_into` solves eqs. 86-89 within the rotor limits
  ``[omega_min, omega_max]``: the roll/pitch part is kept (scaled only if its spread
  alone exceeds the range); for yaw the collective may move by up to
  :data:`YAW_THRUST_SHARE` of it, beyond that the yaw moment is given up; then the
  collective thrust is moved into range. It returns what it gave up and writes the moment the
  rotors really produce, which the rotational loop's anti-windup then sees
  (:func:`~rpfc.control.constraints.law_applied`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpfc.quadrotor.params import P_CD, P_CL, P_G, P_L, P_M

__all__ = [
    "YAW_THRUST_SHARE",
    "CascadeLimits",
    "gave_up",
    "limit_force_into",
    "priority_mixer_into",
]

#: Share of the collective thrust the mixer may move to make room for yaw before it gives
#: yaw up (PX4's multirotor mixer reduces the thrust by up to 15 % for yaw).
YAW_THRUST_SHARE = 0.15

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class CascadeLimits:
    """What the cascade knows of the vehicle's limits.

    Attributes
    ----------
    max_tilt : float
        Largest thrust tilt from the vertical, rad (0 < max_tilt < pi/2).
    min_thrust, max_thrust : float
        Least thrust and thrust cap, N (``[limits] thrust_min`` and ``thrust_max`` times
        the rotors' full thrust ``4 C_L omega_max^2``).
    omega_min, omega_max : float
        Rotor speed limits the mixer respects, rad/s.
    """

    max_tilt: float
    min_thrust: float
    max_thrust: float
    omega_min: float
    omega_max: float


def limit_force_into(
    f_u: FloatArray,
    p: FloatArray,
    max_tilt: float,
    min_thrust: float,
    max_thrust: float,
    f_out: FloatArray,
) -> None:
    """Write the force the cascade can apply (tilt limit, thrust cap) into ``f_out`` (N).

    Examples
    --------
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> p = QuadrotorParams().as_vector()  # M g = 4.903 N
    >>> out = np.empty(3)
    >>> limit_force_into(np.array([10.0, 0.0, 0.0]), p, math.radians(45), 0.0, 1e9, out)
    >>> bool(np.isclose(out[0], 0.5 * 9.80665))  # |f_x| <= |f_z| tan 45 deg
    True
    """
    mg = p[P_M] * p[P_G]
    fx = f_u[0]
    fy = f_u[1]
    fz = f_u[2] - mg  # (76): negative is upward thrust (NED)
    vertical = f_u[2]  # exactly f_u where no limit acts
    if fz < -max_thrust:
        fz = -max_thrust  # the vertical part first
        vertical = fz + mg
    elif fz > -min_thrust:
        fz = -min_thrust
        vertical = fz + mg
    h = math.sqrt(fx * fx + fy * fy)
    hmax = -fz * math.tan(max_tilt) if fz < 0.0 else 0.0
    rest = max_thrust * max_thrust - fz * fz
    if rest < hmax * hmax:
        hmax = math.sqrt(rest) if rest > 0.0 else 0.0
    if h > hmax:
        scale = hmax / h
        fx *= scale
        fy *= scale
    f_out[0] = fx
    f_out[1] = fy
    f_out[2] = vertical


def priority_mixer_into(
    Fz: float,
    moment: FloatArray,
    p: FloatArray,
    omega_min: float,
    omega_max: float,
    omega_c: FloatArray,
    applied: FloatArray,
) -> float:
    """Rotor speed commands within ``[omega_min, omega_max]`` (eqs. 86-89 with priority)
    into ``omega_c``; the moment they produce into ``applied`` (N m). Returns the
    collective thrust given up, N (negative: added).

    Examples
    --------
    A yaw moment beyond the rotors' reach: the collective gives 15 % of the hover thrust
    (0.7355 N) to make room, the rest of the yaw is given up, the roll moment is kept:

    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> par = QuadrotorParams()
    >>> w, m = np.empty(4), np.empty(3)
    >>> up = priority_mixer_into(par.mass * par.gravity, np.array([0.01, 0.0, 5.0]),
    ...                          par.as_vector(), 0.0, 700.0, w, m)
    >>> bool(np.all(w <= 700.0)), round(float(m[0]), 12), bool(0.0 < m[2] < 5.0), round(up, 4)
    (True, 0.01, True, 0.7355)
    """
    cl, cd, arm = p[P_CL], p[P_CD], p[P_L]
    lo = omega_min * omega_min
    hi = omega_max * omega_max
    t0 = Fz / (4.0 * cl)
    mx = moment[0] / (2.0 * arm * cl)
    my = moment[1] / (2.0 * arm * cl)
    mz = moment[2] / (4.0 * cd)
    # omega_c holds the roll/pitch parts (86)-(89) first, then the squared speeds, then
    # the speeds (no work array: the compiled kernels allocate nothing per sample)
    r = omega_c
    r[0], r[1], r[2], r[3] = my, -mx, -my, mx
    rmax = max(r[0], r[1], r[2], r[3])
    rmin = min(r[0], r[1], r[2], r[3])
    k = 1.0
    if rmax - rmin > (hi - lo) * (1.0 + 1e-9):  # the spread alone does not fit: scale
        k = (hi - lo) / (rmax - rmin)
        for i in range(4):
            r[i] *= k
        rmax *= k
        rmin *= k
    # yaw: room is first made by moving the collective by up to YAW_THRUST_SHARE of it
    # (as PX4's multirotor mixer), then the share a in [0, 1] of mz that fits is kept
    top = -math.inf
    bottom = math.inf
    for i in range(4):
        s = t0 + r[i] + (mz if i % 2 == 0 else -mz)
        top = max(top, s)
        bottom = min(bottom, s)
    t = t0
    if top > hi * (1.0 + 1e-9):
        t = max(t0 - (top - hi), (1.0 - YAW_THRUST_SHARE) * t0)
    elif bottom < lo - 1e-9 * hi:
        t = min(t0 + (lo - bottom), (1.0 + YAW_THRUST_SHARE) * t0)
    # decisions at the bounds ignore rounding (tol), so both engines take the same ones
    tol = 1e-9 * hi if math.isfinite(hi) else 0.0
    a = 1.0
    for i in range(4):
        v = mz if i % 2 == 0 else -mz
        base = t + r[i]
        if v > 0.0 and base + v > hi + tol:
            a = min(a, (hi - base) / v) if hi > base else 0.0  # no room: no yaw
        elif v < 0.0 and base + v < lo - tol:
            a = min(a, (lo - base) / v) if base > lo else 0.0
    # then the collective: move t into range
    smax = -math.inf
    smin = math.inf
    for i in range(4):
        s = r[i] + (a * mz if i % 2 == 0 else -a * mz)
        smax = max(smax, s)
        smin = min(smin, s)
    if t + smax > hi + tol:
        t = hi - smax
    if t + smin < lo - tol:
        t = lo - smin
    sq = omega_c
    clipped = False
    for i in range(4):
        s = t + r[i] + (a * mz if i % 2 == 0 else -a * mz)
        if s < lo - tol or s > hi + tol:
            clipped = True
        sq[i] = min(max(s, lo), hi)
    if clipped:  # no collective fits: the moment the rotors produce (62)
        applied[0] = arm * cl * (sq[3] - sq[1])
        applied[1] = arm * cl * (sq[0] - sq[2])
        applied[2] = cd * (sq[0] - sq[1] + sq[2] - sq[3])
    else:  # the command, scaled on the channels given up (exact elsewhere)
        applied[0] = moment[0] * k if k < 1.0 else moment[0]
        applied[1] = moment[1] * k if k < 1.0 else moment[1]
        applied[2] = moment[2] * a if a < 1.0 else moment[2]
    for i in range(4):
        omega_c[i] = math.sqrt(sq[i])
    return float(4.0 * cl * (t0 - t))


def gave_up(moment: FloatArray, applied: FloatArray) -> bool:
    """True if the applied moment differs from the command by more than rounding (a
    relative 1e-9, with a floor of 1e-15 N m): the sample counts as clipped.

    Examples
    --------
    >>> gave_up(np.array([1.0, 0.0, 0.5]), np.array([1.0, 0.0, 0.4]))
    True
    """
    for i in range(moment.shape[0]):
        if abs(applied[i] - moment[i]) > 1e-9 * (abs(moment[i]) + 1e-6):
            return True
    return False
