"""Fixed-step integrators, separate from the dynamics (inputs held over the step).

Each takes ``f(x, w, p) -> x_dot`` and returns the state one step ``dt`` later.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["INTEGRATORS", "euler_step", "rk4_step"]

FloatArray = NDArray[np.float64]
Derivative = Callable[[FloatArray, FloatArray, FloatArray], FloatArray]


def rk4_step(f: Derivative, x: FloatArray, w: FloatArray, p: FloatArray, dt: float) -> FloatArray:
    """Classical fourth-order Runge-Kutta step with ``w`` held constant.

    Examples
    --------
    >>> f = lambda x, w, p: -x
    >>> float(rk4_step(f, np.array([1.0]), np.zeros(0), np.zeros(0), 0.1)[0])  # doctest: +NUMBER
    0.904837
    """
    k1 = f(x, w, p)
    k2 = f(x + 0.5 * dt * k1, w, p)
    k3 = f(x + 0.5 * dt * k2, w, p)
    k4 = f(x + dt * k3, w, p)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler_step(f: Derivative, x: FloatArray, w: FloatArray, p: FloatArray, dt: float) -> FloatArray:
    """Explicit Euler step with ``w`` held constant.

    Examples
    --------
    >>> f = lambda x, w, p: -x
    >>> euler_step(f, np.array([1.0]), np.zeros(0), np.zeros(0), 0.1).tolist()
    [0.9]
    """
    return x + dt * f(x, w, p)


#: Integrators by scenario name.
INTEGRATORS: dict[str, Callable[..., FloatArray]] = {"rk4": rk4_step, "euler": euler_step}
