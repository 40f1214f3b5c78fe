"""Commands and disturbances of a linear simulation: step, ramp, sine or a sampled array.

Each signal gives one value per channel and sample, shape ``(K, m)``, at the sample times
``t`` (s). A number or a sequence of ``m`` numbers means a step at ``t = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.errors import DesignError

__all__ = ["Ramp", "SignalLike", "Sine", "Step", "signal_values"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Step:
    """``amplitude`` from ``at`` seconds on (0 before).

    Parameters
    ----------
    amplitude : float or sequence of float
        Value per channel (a scalar applies to every channel), in the unit of the signal.
    at : float
        Start time, s.

    Examples
    --------
    >>> Step(2.0, at=1.0).values(np.array([0.0, 1.0, 2.0]), 1).ravel().tolist()
    [0.0, 2.0, 2.0]
    """

    amplitude: float | tuple[float, ...] = 1.0
    at: float = 0.0

    def values(self, t: FloatArray, m: int) -> FloatArray:
        """Samples at ``t``, shape (K, m).

        Parameters
        ----------
        t : ndarray, shape (K,)
            Sample times, s.
        m : int
            Number of channels.

        Returns
        -------
        ndarray, shape (K, m)
            ``amplitude`` per channel where ``t >= at``, else 0, in the unit of the signal.

        Raises
        ------
        DesignError
            ``amplitude`` is neither one number nor ``m`` finite numbers.
        """
        a = _per_channel(self.amplitude, m, "amplitude")
        return np.where((t >= self.at - 1e-12)[:, None], a[None, :], 0.0)


@dataclass(frozen=True)
class Ramp:
    """``slope (t - at)`` from ``at`` seconds on (0 before).

    Parameters
    ----------
    slope : float or sequence of float
        Rate per channel (a scalar applies to every channel), in the unit of the signal
        per s.
    at : float
        Start time, s.

    Examples
    --------
    >>> Ramp(0.5, at=1.0).values(np.array([0.0, 1.0, 3.0]), 1).ravel().tolist()
    [0.0, 0.0, 1.0]
    """

    slope: float | tuple[float, ...] = 1.0
    at: float = 0.0

    def values(self, t: FloatArray, m: int) -> FloatArray:
        """Samples at ``t``, shape (K, m).

        Parameters
        ----------
        t : ndarray, shape (K,)
            Sample times, s.
        m : int
            Number of channels.

        Returns
        -------
        ndarray, shape (K, m)
            ``slope * max(t - at, 0)`` per channel, in the unit of the signal.

        Raises
        ------
        DesignError
            ``slope`` is neither one number nor ``m`` finite numbers.
        """
        s = _per_channel(self.slope, m, "slope")
        return np.maximum(t - self.at, 0.0)[:, None] * s[None, :]


@dataclass(frozen=True)
class Sine:
    """``amplitude sin(2 pi frequency t + phase)``, from ``t = 0``.

    Parameters
    ----------
    amplitude : float or sequence of float
        Amplitude per channel (a scalar applies to every channel), in the unit of the
        signal.
    frequency : float
        Frequency, Hz.
    phase : float
        Phase at ``t = 0``, rad.

    Examples
    --------
    >>> Sine(1.0, 0.25).values(np.array([0.0, 1.0]), 1).round(12).ravel().tolist()
    [0.0, 1.0]
    """

    amplitude: float | tuple[float, ...] = 1.0
    frequency: float = 1.0
    phase: float = 0.0

    def values(self, t: FloatArray, m: int) -> FloatArray:
        """Samples at ``t``, shape (K, m).

        Parameters
        ----------
        t : ndarray, shape (K,)
            Sample times, s.
        m : int
            Number of channels.

        Returns
        -------
        ndarray, shape (K, m)
            ``amplitude * sin(2 pi frequency t + phase)`` per channel, in the unit of the signal.

        Raises
        ------
        DesignError
            ``amplitude`` is neither one number nor ``m`` finite numbers.
        """
        a = _per_channel(self.amplitude, m, "amplitude")
        return np.sin(2.0 * np.pi * self.frequency * t + self.phase)[:, None] * a[None, :]


#: What a command or disturbance may be: a number / per-channel numbers (a step at 0),
#: :class:`Step`, :class:`Ramp`, :class:`Sine`, or an array of shape (K, m) or (K,).
SignalLike = Union[float, Step, Ramp, Sine, ArrayLike]  # noqa: UP007


def _numbers(value: object) -> bool:
    """True if ``value`` is a number or an array of numbers (not text, not booleans)."""
    try:
        return np.asarray(value).dtype.kind in "iuf"
    except (TypeError, ValueError):  # ragged
        return False


def _per_channel(value: object, m: int, name: str) -> FloatArray:
    if not _numbers(value):
        raise DesignError(f"{name} must be a number or {m} numbers, got {value!r}")
    try:
        a = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{name} must be a number or {m} numbers, got {value!r}") from exc
    if a.size == 1:
        a = np.full(m, a[0])
    if a.shape != (m,) or not np.all(np.isfinite(a)):
        raise DesignError(f"{name} must be a finite number or {m} finite numbers, got {value!r}")
    return a


def signal_values(spec: object, t: FloatArray, m: int, name: str) -> FloatArray:
    """The samples of a :data:`SignalLike` at ``t``, shape (K, m).

    Raises
    ------
    DesignError
        Naming ``name``, if the signal has the wrong shape or non-finite values, or a
        start time ``at`` before 0, or after ``t[-1]`` for a non-zero signal (it would
        never act).

    Examples
    --------
    >>> signal_values(1.5, np.array([0.0, 0.1]), 2, "command").tolist()
    [[1.5, 1.5], [1.5, 1.5]]
    """
    for kind in (Step, Ramp, Sine):
        if isinstance(spec, kind):
            for field in ("at", "frequency", "phase"):
                v = getattr(spec, field, 0.0)
                if isinstance(v, bool) or not _numbers(v) or not np.isfinite(v):
                    raise DesignError(f"{name}.{field} must be a finite number, got {v!r}")
            at = getattr(spec, "at", 0.0)
            if at < 0.0:
                raise DesignError(
                    f"{name}.at must be >= 0 s (a step before the start is a step at 0), got {at!r}"
                )
            out = spec.values(t, m)
            size = getattr(spec, "amplitude", getattr(spec, "slope", 0.0))
            if at > t[-1] + 1e-12 and np.any(_per_channel(size, m, name) != 0.0):
                raise DesignError(
                    f"{name}.at = {at:g} s is after the run's end ({t[-1]:g} s): the {name} "
                    "would never act"
                )
            break
    else:
        if not _numbers(spec):
            raise DesignError(
                f"{name} must be a number, Step, Ramp, Sine or an array of numbers, got {spec!r}"
            )
        try:
            arr = np.asarray(spec, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise DesignError(
                f"{name} must be a number, Step, Ramp, Sine or an array, got {spec!r}"
            ) from exc
        if arr.ndim <= 1 and arr.size in (1, m) and not (arr.ndim == 1 and arr.size == t.size > m):
            out = Step(tuple(_per_channel(arr, m, name).tolist())).values(t, m)
        else:
            if arr.ndim == 1 and m == 1:
                arr = arr.reshape(-1, 1)
            if arr.shape != (t.size, m):
                raise DesignError(
                    f"{name} as an array must have shape (samples, m) = ({t.size}, {m}), "
                    f"got {arr.shape}"
                )
            out = arr
    if not np.all(np.isfinite(out)):
        raise DesignError(f"{name} has non-finite values")
    return np.ascontiguousarray(out, dtype=np.float64)
