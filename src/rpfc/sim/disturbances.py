"""Disturbances: components with the interface ``disturbance(t) -> (F_d, M_d)``.

The contract (users may add their own): a disturbance is any object with a method
``__call__(self, t: ndarray) -> tuple[ndarray, ndarray]`` mapping times (s, shape (K,))
to the force F_d (N) and the moment M_d (N m), each of shape (K, 3). The moment is in
the BODY frame (forward-right-down); the force is in the body frame too unless the
component has an attribute ``frame = "inertial"``. They enter the dynamics as
``F = F_p + F_d`` and ``M = M_p + M_d`` (eqs. 58-59) and are held over each
integration step.

The paper's conditions (Table 4, fitted signs, docs/readings.md):

=========  ===========================  ===========================
condition  F_d (body, N)                M_d (body, N m)
=========  ===========================  ===========================
1          0                            0
2          (d_x, -d_y, d_z)             (d_P, d_Q, -d_R)
3          (d_x, -d_y, d_z) cos(w_d t)  (d_P, d_Q, -d_R) sin(w_d t)
=========  ===========================  ===========================

Each built-in component is one scalar formula written once: the component's
``__call__`` runs :func:`disturbance_sample_into` over the times (compiled by numba when
it is installed) and the batch kernel of :mod:`rpfc.campaign.batch` runs
:func:`disturbance_input_into` sample by sample, from the component's
:meth:`parameters` vector (layout :data:`DISTURBANCE_PARAMETERS`; codes from
:data:`rpfc.sim.kinds.DISTURBANCE_KINDS`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from rpfc._jit import jitable, njit
from rpfc.sim.kinds import DISTURBANCE_KINDS, FRAMES

__all__ = [
    "DISTURBANCE_COMPONENTS",
    "DISTURBANCE_INPUT_WIDTH",
    "DISTURBANCE_KEYS",
    "DISTURBANCE_PARAMETERS",
    "PAPER_DISTURBANCE_FREQUENCY",
    "ConstantDisturbance",
    "Disturbance",
    "NoDisturbance",
    "PeriodicDisturbance",
    "disturbance_input_into",
    "disturbance_sample_into",
]

FloatArray = NDArray[np.float64]

#: Layout of a built-in disturbance's parameter vector (:meth:`ConstantDisturbance.
#: parameters`...): the kind's index in DISTURBANCE_KINDS, force (3) N, moment (3) N m,
#: angular frequency rad/s, and the force's frame (index in FRAMES: 0 body, 1 inertial).
DISTURBANCE_PARAMETERS = (
    "code",
    "force_x",
    "force_y",
    "force_z",
    "moment_x",
    "moment_y",
    "moment_z",
    "angular_frequency",
    "frame",
)
DIST_CODE, DIST_FORCE, DIST_MOMENT, DIST_ANGULAR_FREQUENCY, DIST_FRAME = 0, 1, 4, 7, 8
NONE = DISTURBANCE_KINDS.index("none")
CONSTANT = DISTURBANCE_KINDS.index("constant")
PERIODIC = DISTURBANCE_KINDS.index("periodic")
INERTIAL = FRAMES.index("inertial")

#: The fitted w_d of the paper's periodic disturbance, rad/s (Table 1 prints 2 pi / 3;
#: see docs/readings.md): the default of the component and of ``[disturbance]``.
PAPER_DISTURBANCE_FREQUENCY = 2.0 * math.pi / 10.0

#: Columns of the disturbance inputs per sample (``w[4:13]`` of the dynamics' input):
#: body force (N), body moment (N m), inertial force (N).
DISTURBANCE_INPUT_WIDTH = 9
IN_BODY_FORCE, IN_MOMENT, IN_INERTIAL_FORCE = 0, 3, 6


@jitable
def disturbance_sample_into(p: FloatArray, t: float, out: FloatArray) -> None:
    """Force (N) and moment (N m) at ``t`` into ``out[0:3]``, ``out[3:6]``, for the
    built-in disturbance whose parameter vector is ``p``."""
    code = int(p[DIST_CODE])
    fs = 1.0  # constant (Condition 2)
    ms = 1.0
    if code == NONE:
        for i in range(6):
            out[i] = 0.0
        return
    if code == PERIODIC:  # Condition 3: force cos(w t), moment sin(w t)
        wt = p[DIST_ANGULAR_FREQUENCY] * t
        fs = math.cos(wt)
        ms = math.sin(wt)
    for i in range(3):
        out[i] = fs * p[DIST_FORCE + i]
        out[3 + i] = ms * p[DIST_MOMENT + i]


@jitable
def disturbance_input_into(p: FloatArray, t: float, out: FloatArray) -> None:
    """The disturbance inputs at ``t`` (layout ``IN_*``, 9 values): the force in the body or
    the inertial columns according to the frame, the moment in the body frame."""
    inertial = int(p[DIST_FRAME]) == INERTIAL
    for i in range(DISTURBANCE_INPUT_WIDTH):
        out[i] = 0.0
    disturbance_sample_into(p, t, out)  # body force and moment
    if inertial:
        for i in range(3):
            out[IN_INERTIAL_FORCE + i] = out[IN_BODY_FORCE + i]
            out[IN_BODY_FORCE + i] = 0.0


def _disturbances_into_py(p: FloatArray, t: FloatArray, F: FloatArray, M: FloatArray) -> None:
    row = np.empty(6)
    for k in range(t.shape[0]):
        disturbance_sample_into(p, t[k], row)
        for i in range(3):
            F[k, i] = row[i]
            M[k, i] = row[3 + i]


@functools.cache
def _disturbances_into() -> Callable[..., None]:
    """The compiled loop over the times, made on first use (importing this module
    compiles nothing and loads no numba)."""
    return njit(_disturbances_into_py)


def _evaluate(p: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Force and moment of parameters ``p`` at the times ``t``, each shape (K, 3)."""
    tv = np.ascontiguousarray(np.asarray(t, dtype=np.float64).reshape(-1))
    F = np.empty((tv.size, 3))
    M = np.empty((tv.size, 3))
    _disturbances_into()(p, tv, F, M)
    return F, M


def _parameters(
    code: int,
    force: tuple[float, float, float],
    moment: tuple[float, float, float],
    angular_frequency: float,
    frame: str,
) -> FloatArray:
    return np.array(
        [code, *force, *moment, angular_frequency, FRAMES.index(frame)], dtype=np.float64
    )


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
    code: ClassVar[int] = NONE
    kind: ClassVar[str] = "none"
    keys: ClassVar[tuple[str, ...]] = ()

    def parameters(self) -> FloatArray:
        """Parameter vector (layout :data:`DISTURBANCE_PARAMETERS`).

        Returns
        -------
        ndarray, shape (9,)
            The kind's code (:data:`~rpfc.sim.kinds.DISTURBANCE_KINDS` index), then its
            values in the layout of :data:`DISTURBANCE_PARAMETERS` (N, N m, rad/s, frame).
        """
        return _parameters(self.code, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, self.frame)

    def __call__(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        return _evaluate(self.parameters(), t)


@dataclass(frozen=True)
class ConstantDisturbance:
    """Constant body force and moment (Condition 2).

    Attributes
    ----------
    force : tuple of 3 float
        F_d, N, in ``frame``.
    moment : tuple of 3 float
        M_d, N m, body frame.
    frame : str
        Frame of the force: "body" or "inertial".

    Examples
    --------
    >>> f, m = ConstantDisturbance((0.5, -0.5, 0.5), (0.07, 0.07, -0.07))(np.zeros(1))
    >>> f.tolist(), m.tolist()
    ([[0.5, -0.5, 0.5]], [[0.07, 0.07, -0.07]])
    """

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    moment: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame: str = "body"
    code: ClassVar[int] = CONSTANT
    kind: ClassVar[str] = "constant"
    keys: ClassVar[tuple[str, ...]] = ("force", "moment", "frame")

    def parameters(self) -> FloatArray:
        """Parameter vector (layout :data:`DISTURBANCE_PARAMETERS`).

        Returns
        -------
        ndarray, shape (9,)
            The kind's code (:data:`~rpfc.sim.kinds.DISTURBANCE_KINDS` index), then its
            values in the layout of :data:`DISTURBANCE_PARAMETERS` (N, N m, rad/s, frame).
        """
        return _parameters(self.code, self.force, self.moment, 0.0, self.frame)

    def __call__(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        return _evaluate(self.parameters(), t)


@dataclass(frozen=True)
class PeriodicDisturbance:
    """Force ``F cos(w t)`` and moment ``M sin(w t)`` in the body frame (Condition 3).

    Attributes
    ----------
    force : tuple of 3 float
        F amplitude, N, in ``frame``.
    moment : tuple of 3 float
        M amplitude, N m, body frame.
    angular_frequency : float
        w_d, rad/s.
    frame : str
        Frame of the force: "body" or "inertial".

    Examples
    --------
    >>> d = PeriodicDisturbance((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), math.pi)
    >>> f, m = d(np.array([0.5]))
    >>> round(float(f[0, 0]), 12), float(m[0, 2])
    (0.0, 1.0)
    """

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    moment: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_frequency: float = PAPER_DISTURBANCE_FREQUENCY
    frame: str = "body"
    code: ClassVar[int] = PERIODIC
    kind: ClassVar[str] = "periodic"
    keys: ClassVar[tuple[str, ...]] = ("force", "moment", "angular_frequency", "frame")

    def parameters(self) -> FloatArray:
        """Parameter vector (layout :data:`DISTURBANCE_PARAMETERS`).

        Returns
        -------
        ndarray, shape (9,)
            The kind's code (:data:`~rpfc.sim.kinds.DISTURBANCE_KINDS` index), then its
            values in the layout of :data:`DISTURBANCE_PARAMETERS` (N, N m, rad/s, frame).
        """
        return _parameters(self.code, self.force, self.moment, self.angular_frequency, self.frame)

    def __call__(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        return _evaluate(self.parameters(), t)


#: The component of each ``[disturbance] kind`` (one class per kind, in DISTURBANCE_KINDS
#: order): a component's ``keys`` are the ``[disturbance]`` keys it is built from.
DISTURBANCE_COMPONENTS: dict[
    str, type[NoDisturbance | ConstantDisturbance | PeriodicDisturbance]
] = {c.kind: c for c in (NoDisturbance, ConstantDisturbance, PeriodicDisturbance)}
#: The ``[disturbance]`` keys each kind reads (besides ``kind``).
DISTURBANCE_KEYS: dict[str, tuple[str, ...]] = {
    k: c.keys for k, c in DISTURBANCE_COMPONENTS.items()
}
if tuple(DISTURBANCE_COMPONENTS) != DISTURBANCE_KINDS:  # pragma: no cover
    raise ImportError("DISTURBANCE_COMPONENTS must list every kind, in DISTURBANCE_KINDS order")
