"""Position commands: components with the interface ``command(t) -> zeta_c``.

The contract (users may add their own): a command is any object with a method
``__call__(self, t: ndarray) -> ndarray`` that maps an array of times (s, shape (K,))
to inertial NED positions (m, shape (K, 3)). It must be a pure function of time.
The simulators evaluate it once for all samples before the flight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "AsPrintedCommand",
    "Command",
    "HoverCommand",
    "PaperCommand",
    "StepCommand",
]

FloatArray = NDArray[np.float64]


@runtime_checkable
class Command(Protocol):
    """Interface of a position command: times (s) -> positions (m), shape (K, 3).

    Examples
    --------
    Any object with such a ``__call__`` is a command, e.g. a climb at 0.5 m/s (NED: up is
    negative z):

    >>> class Climb:
    ...     def __call__(self, t):
    ...         t = np.asarray(t, dtype=float)
    ...         return np.column_stack([np.zeros_like(t), np.zeros_like(t), -0.5 * t])
    >>> isinstance(Climb(), Command), isinstance(StepCommand(), Command)
    (True, True)
    >>> Climb()(np.array([1.0, 2.0])).tolist()
    [[0.0, 0.0, -0.5], [0.0, 0.0, -1.0]]
    """

    def __call__(self, t: FloatArray) -> FloatArray:  # pragma: no cover - protocol
        """Positions at the times ``t``."""
        ...


@dataclass(frozen=True)
class PaperCommand:
    """The paper's command (eq. 90, fitted reading):
    ``[c_x sin(w t); c_y (1 - cos(w t)); -c_z]``.

    Attributes
    ----------
    amplitude : tuple of 3 float
        (c_x, c_y, c_z), m.
    angular_frequency : float
        w_c, rad/s.

    Examples
    --------
    >>> PaperCommand()(np.array([0.0])).tolist()
    [[0.0, 0.0, -2.0]]
    """

    amplitude: tuple[float, float, float] = (2.5, 2.5, 2.0)
    angular_frequency: float = 2.0 * math.pi / 100.0

    def __call__(self, t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        cx, cy, cz = self.amplitude
        wt = self.angular_frequency * t
        return np.column_stack([cx * np.sin(wt), cy * (1.0 - np.cos(wt)), np.full_like(t, -cz)])


@dataclass(frozen=True)
class AsPrintedCommand:
    """Eq. 90 exactly as printed: ``[c_x sin(w t); c_y cos(w t); +c_z]`` (an erratum).

    From y(0) = 0 the ``c_y cos`` term is a 2.5 m step, and ``+c_z`` in NED asks for a
    downward acceleration; both controllers diverge with it.

    Examples
    --------
    >>> AsPrintedCommand()(np.array([0.0])).tolist()
    [[0.0, 2.5, 2.0]]
    """

    amplitude: tuple[float, float, float] = (2.5, 2.5, 2.0)
    angular_frequency: float = 2.0 * math.pi / 100.0

    def __call__(self, t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        cx, cy, cz = self.amplitude
        wt = self.angular_frequency * t
        return np.column_stack([cx * np.sin(wt), cy * np.cos(wt), np.full_like(t, cz)])


@dataclass(frozen=True)
class HoverCommand:
    """Hold a fixed position (default the origin).

    Examples
    --------
    >>> HoverCommand()(np.array([0.0, 1.0])).shape
    (2, 3)
    """

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __call__(self, t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        return np.tile(np.asarray(self.position, dtype=float), (t.size, 1))


@dataclass(frozen=True)
class StepCommand:
    """A step to ``amplitude`` (m, NED) at ``t >= start`` (s) from the origin.

    Examples
    --------
    >>> StepCommand((1.0, 0.0, -1.0), start=0.5)(np.array([0.0, 1.0])).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, -1.0]]
    """

    amplitude: tuple[float, float, float] = (1.0, 1.0, -1.0)
    start: float = 0.0

    def __call__(self, t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        on = (t >= self.start).astype(float)[:, None]
        return on * np.asarray(self.amplitude, dtype=float)[None, :]
