"""Disturbances: components with the interface ``disturbance(t) -> (F_d, M_d)``.

The contract (users may add their own): a disturbance is any object with a method
``__call__(self, t: ndarray) -> tuple[ndarray, ndarray]`` mapping times (s, shape (K,))
to the force F_d (N) and the moment M_d (N m), each of shape (K, 3). The moment is in
the BODY frame (forward-right-down); the force is in the body frame too unless the
component has an attribute ``frame = "inertial"``. They enter the dynamics as
``F = F_p + F_d`` and ``M = M_p + M_d`` (eqs. 58-59) and are held over each
integration step.

The paper's conditions (Table 4, fitted signs, SPEC.md §7):

=========  ===========================  ===========================
condition  F_d (body, N)                M_d (body, N m)
=========  ===========================  ===========================
1          0                            0
2          (d_x, -d_y, d_z)             (d_P, d_Q, -d_R)
3          (d_x, -d_y, d_z) cos(w_d t)  (d_P, d_Q, -d_R) sin(w_d t)
=========  ===========================  ===========================
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ConstantDisturbance",
    "Disturbance",
    "NoDisturbance",
    "PeriodicDisturbance",
]

FloatArray = NDArray[np.float64]


@runtime_checkable
class Disturbance(Protocol):
    """Interface: times (s) -> (force N, moment N m), body frame, each shape (K, 3).

    Examples
    --------
    A user-defined constant push of 0.2 N north, declared in the inertial frame:

    >>> class Push:
    ...     frame = "inertial"
    ...     def __call__(self, t):
    ...         k = np.asarray(t).size
    ...         return np.tile([0.2, 0.0, 0.0], (k, 1)), np.zeros((k, 3))
    >>> isinstance(Push(), Disturbance), isinstance(NoDisturbance(), Disturbance)
    (True, True)
    >>> f, m = Push()(np.zeros(4))
    >>> f.shape, m.shape, f[0].tolist()
    ((4, 3), (4, 3), [0.2, 0.0, 0.0])
    """

    def __call__(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:  # pragma: no cover
        """Force and moment at the times ``t``."""
        ...


@dataclass(frozen=True)
class NoDisturbance:
    """Condition 1: no disturbance.

    Attributes
    ----------
    frame : str
        Always "body".

    Examples
    --------
    >>> f, m = NoDisturbance()(np.zeros(2))
    >>> f.shape, float(abs(m).sum())
    ((2, 3), 0.0)
    """

    frame: str = "body"

    def __call__(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        k = np.asarray(t).size
        return np.zeros((k, 3)), np.zeros((k, 3))


@dataclass(frozen=True)
class ConstantDisturbance:
    """Constant body force and moment (Condition 2).

    Examples
    --------
    >>> f, m = ConstantDisturbance((0.5, -0.5, 0.5), (0.07, 0.07, -0.07))(np.zeros(1))
    >>> f.tolist(), m.tolist()
    ([[0.5, -0.5, 0.5]], [[0.07, 0.07, -0.07]])
    """

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    moment: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame: str = "body"

    def __call__(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        k = np.asarray(t).size
        return (np.tile(np.asarray(self.force, float), (k, 1)),
                np.tile(np.asarray(self.moment, float), (k, 1)))


@dataclass(frozen=True)
class PeriodicDisturbance:
    """Force ``F cos(w t)`` and moment ``M sin(w t)`` in the body frame (Condition 3).

    Examples
    --------
    >>> d = PeriodicDisturbance((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), math.pi)
    >>> f, m = d(np.array([0.5]))
    >>> round(float(f[0, 0]), 12), float(m[0, 2])
    (0.0, 1.0)
    """

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    moment: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_frequency: float = 2.0 * math.pi / 10.0
    frame: str = "body"

    def __call__(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        wt = self.angular_frequency * np.asarray(t, dtype=float)
        return (np.cos(wt)[:, None] * np.asarray(self.force, float)[None, :],
                np.sin(wt)[:, None] * np.asarray(self.moment, float)[None, :])
