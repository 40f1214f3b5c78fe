"""Fixed-step integrators, separate from the dynamics (inputs held over the step).

The RK4 scheme is written once: its stages in :data:`RK4_STAGES` (each stage's state is
``x + h dt k_prev``), their arithmetic in :func:`stage_into` and :func:`rk4_combine_into`.
:func:`rk4_step` / :func:`euler_step` take any ``f(x, w, p) -> x_dot`` and return the
state one step ``dt`` later; :func:`rk4_step_into` / :func:`euler_step_into` advance the
quadrotor state in place. The flight engines run the same stages one at a time over a
block of flights (:mod:`rpfc.sim.sample`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable
from rpfc.quadrotor.dynamics import (
    attitude_trig_lanes,
    derivative_columns,
    derivative_lanes,
    quadrotor_derivative_into,
)

__all__ = [
    "INTEGRATORS",
    "INTEGRATORS_INTO",
    "RK4_STAGES",
    "euler_step",
    "euler_step_into",
    "rk4_combine_into",
    "rk4_step",
    "rk4_step_into",
    "rk4_value",
    "stage_into",
    "stage_value",
    "step_lanes",
]

FloatArray = NDArray[np.float64]
Derivative = Callable[[FloatArray, FloatArray, FloatArray], FloatArray]


#: The fraction of dt of each RK4 stage after the first: ``k_{i+1} = f(x + h_i dt k_i)``.
RK4_STAGES = (0.5, 0.5, 1.0)


@jitable
def stage_value(x: float, h: float, k: float) -> float:
    """A stage's state ``x + h k`` (an explicit Euler step with ``h = dt``)."""
    return x + h * k


@jitable
def rk4_value(x: float, dt: float, k1: float, k2: float, k3: float, k4: float) -> float:
    """``x + dt/6 (k1 + 2 k2 + 2 k3 + k4)``."""
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@jitable
def stage_into(x: FloatArray, h: float, k: FloatArray, out: FloatArray) -> None:
    """``out = x + h k`` (``out`` may be ``x``)."""
    for i in range(x.shape[0]):
        out[i] = stage_value(x[i], h, k[i])


@jitable
def rk4_combine_into(
    x: FloatArray, dt: float, k1: FloatArray, k2: FloatArray, k3: FloatArray, k4: FloatArray
) -> None:
    """``x += dt/6 (k1 + 2 k2 + 2 k3 + k4)`` in place."""
    for i in range(x.shape[0]):
        x[i] = rk4_value(x[i], dt, k1[i], k2[i], k3[i], k4[i])


@jitable
def step_lanes(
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
    """Advance flights ``0 .. N - 1`` (the columns of ``x`` (16, N), inputs ``w`` (13, N)
    held, parameters ``p`` (9, N)) by one step ``dt[f]``: RK4 where ``rk4[f]``, else
    explicit Euler. ``k`` (4, 16, N) and ``tmp`` (16, N) are work; ``trig`` (6, N) holds
    on return the cos and sin of the new states' Euler angles
    (:func:`~rpfc.quadrotor.dynamics.attitude_trig_lanes`), and on entry those of ``x``
    if ``trig_given`` (the engines keep them from the step before: the loops' states
    and the next step read them). Stage by stage across the flights, branch-free (both
    results, then a select), so the compiled loops are vectorised across the flights;
    each flight's arithmetic is that of :func:`rk4_step_into` / :func:`euler_step_into`."""
    if not trig_given:
        attitude_trig_lanes(x, trig, N)
    derivative_columns(x, w, p, trig, k[0], N)
    for s in range(len(RK4_STAGES)):
        h = RK4_STAGES[s]
        ks = k[s]
        for i in range(x.shape[0]):
            for f in range(N):
                tmp[i, f] = stage_value(x[i, f], h * dt[f], ks[i, f])
        derivative_lanes(tmp, w, p, trig, k[s + 1], N)
    k1, k2, k3, k4 = k[0], k[1], k[2], k[3]
    for i in range(x.shape[0]):
        for f in range(N):
            xi = x[i, f]
            four = rk4_value(xi, dt[f], k1[i, f], k2[i, f], k3[i, f], k4[i, f])
            x[i, f] = four if rk4[f] else stage_value(xi, dt[f], k1[i, f])
    attitude_trig_lanes(x, trig, N)


def rk4_step_into(
    x: FloatArray,
    w: FloatArray,
    p: FloatArray,
    dt: float,
    k1: FloatArray,
    k2: FloatArray,
    k3: FloatArray,
    k4: FloatArray,
    tmp: FloatArray,
) -> None:
    """Advance the quadrotor state ``x`` in place by one RK4 step, ``w`` held.

    ``k1..k4`` and ``tmp`` are work arrays of the state's size.

    Examples
    --------
    >>> from rpfc.quadrotor.dynamics import hover_state
    >>> from rpfc.quadrotor.params import QuadrotorParams
    >>> par = QuadrotorParams()
    >>> x = hover_state(par); w = np.concatenate([x[12:], np.zeros(9)])
    >>> work = [np.empty(16) for _ in range(5)]
    >>> rk4_step_into(x, w, par.as_vector(), 0.01, *work)
    >>> bool(np.allclose(x, hover_state(par), atol=1e-12))
    True
    """
    ks = (k1, k2, k3, k4)
    quadrotor_derivative_into(x, w, p, k1)
    for i, h in enumerate(RK4_STAGES):
        stage_into(x, h * dt, ks[i], tmp)
        quadrotor_derivative_into(tmp, w, p, ks[i + 1])
    rk4_combine_into(x, dt, k1, k2, k3, k4)


def euler_step_into(
    x: FloatArray,
    w: FloatArray,
    p: FloatArray,
    dt: float,
    k1: FloatArray,
    k2: FloatArray,
    k3: FloatArray,
    k4: FloatArray,
    tmp: FloatArray,
) -> None:
    """Advance the quadrotor state ``x`` in place by one explicit Euler step, ``w`` held
    (the signature of :func:`rk4_step_into`; only ``k1`` is used)."""
    quadrotor_derivative_into(x, w, p, k1)
    stage_into(x, dt, k1, x)


def rk4_step(f: Derivative, x: FloatArray, w: FloatArray, p: FloatArray, dt: float) -> FloatArray:
    """Classical fourth-order Runge-Kutta step with ``w`` held constant.

    Parameters
    ----------
    f : callable
        The derivative ``f(x, w, p) -> x_dot`` (units of ``x`` per s).
    x : ndarray
        The state at the start of the step (left unchanged).
    w : ndarray
        The input, held over the step.
    p : ndarray
        The parameters passed to ``f``.
    dt : float
        The step, s.

    Returns
    -------
    ndarray
        The state after ``dt``.

    Examples
    --------
    >>> f = lambda x, w, p: -x
    >>> float(rk4_step(f, np.array([1.0]), np.zeros(0), np.zeros(0), 0.1)[0])  # doctest: +NUMBER
    0.904837
    """
    xv = np.array(x, dtype=np.float64)
    tmp = np.empty_like(xv)
    ks = [np.asarray(f(xv, w, p), dtype=np.float64)]
    for h in RK4_STAGES:
        stage_into(xv, h * dt, ks[-1], tmp)
        ks.append(np.asarray(f(tmp, w, p), dtype=np.float64))
    rk4_combine_into(xv, dt, *ks)
    return xv


def euler_step(f: Derivative, x: FloatArray, w: FloatArray, p: FloatArray, dt: float) -> FloatArray:
    """Explicit Euler step with ``w`` held constant.

    Parameters
    ----------
    f : callable
        The derivative ``f(x, w, p) -> x_dot`` (units of ``x`` per s).
    x : ndarray
        The state at the start of the step (left unchanged).
    w : ndarray
        The input, held over the step.
    p : ndarray
        The parameters passed to ``f``.
    dt : float
        The step, s.

    Returns
    -------
    ndarray
        The state after ``dt``.

    Examples
    --------
    >>> f = lambda x, w, p: -x
    >>> euler_step(f, np.array([1.0]), np.zeros(0), np.zeros(0), 0.1).tolist()
    [0.9]
    """
    xv = np.array(x, dtype=np.float64)
    stage_into(xv, dt, np.asarray(f(xv, w, p), dtype=np.float64), xv)
    return xv


#: Integrators by scenario name.
INTEGRATORS: dict[str, Callable[..., FloatArray]] = {"rk4": rk4_step, "euler": euler_step}
#: In-place quadrotor integrators by scenario name (same signature).
INTEGRATORS_INTO: dict[str, Callable[..., None]] = {"rk4": rk4_step_into, "euler": euler_step_into}
