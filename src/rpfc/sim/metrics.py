"""Performance metrics of the paper (docs/equations.md).

``ISE_l = sum_k e_l(k)^2`` — a plain sum over the samples (no dt), with
``e = [zeta_c - zeta; eta_c - eta]`` (angles in rad); ``MSV_l = mean_k O_l(k)^2`` of the
actual rotor speeds, (rad/s)^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["ISE_KEYS", "MSV_KEYS", "FlightMetrics", "ise", "msv"]

#: Keys of the ISE dictionary, in the order of e = [zeta_c - zeta; eta_c - eta].
ISE_KEYS = ("x", "y", "z", "phi", "theta", "psi")
#: Keys of the MSV dictionary, rotors 1-4.
MSV_KEYS = ("omega1", "omega2", "omega3", "omega4")


def ise(
    command: ArrayLike, output: ArrayLike, keys: tuple[str, ...] = ISE_KEYS
) -> dict[str, float]:
    """Integral (sum) of squared error per channel.

    Parameters
    ----------
    command, output : array_like, shape (K, len(keys))
        The commanded and the flown signals per sample (m or rad).
    keys : tuple of str, optional
        The channels' names (default :data:`ISE_KEYS`).

    Returns
    -------
    dict
        Channel -> ``sum_k (command - output)^2`` (m^2 or rad^2; no dt).

    Examples
    --------
    >>> ise([[1.0, 0.0]], [[0.0, 0.0]], keys=("a", "b"))
    {'a': 1.0, 'b': 0.0}
    """
    e = np.asarray(command, dtype=float) - np.asarray(output, dtype=float)
    return {k: float(v) for k, v in zip(keys, np.sum(e * e, axis=0), strict=True)}


def msv(speeds: ArrayLike, keys: tuple[str, ...] = MSV_KEYS) -> dict[str, float]:
    """Mean squared value per rotor.

    Parameters
    ----------
    speeds : array_like, shape (K, 4)
        The rotor speeds per sample, rad/s.
    keys : tuple of str, optional
        The rotors' names (default :data:`MSV_KEYS`).

    Returns
    -------
    dict
        Rotor -> ``mean_k speed^2``, (rad/s)^2.

    Examples
    --------
    >>> msv([[1.0, 2.0, 3.0, 4.0], [3.0, 2.0, 1.0, 0.0]])
    {'omega1': 5.0, 'omega2': 4.0, 'omega3': 5.0, 'omega4': 8.0}
    """
    s = np.asarray(speeds, dtype=float)
    return {k: float(v) for k, v in zip(keys, np.mean(s * s, axis=0), strict=True)}


def _column_sums(e: NDArray[np.float64]) -> NDArray[np.float64]:
    # along axis 0 of a C-ordered (K, n) array NumPy adds the rows in order (no pairwise
    # blocking): the sums of a kernel that accumulates sample by sample, bit for bit
    return np.asarray(np.sum(e * e, axis=0), dtype=np.float64)


@dataclass(frozen=True)
class FlightMetrics:
    """The metrics of one flight: ISE per output, MSV per rotor, largest tilt.

    Attributes
    ----------
    ise : dict
        Output (:data:`ISE_KEYS`) -> sum of squared error, m^2 or rad^2 (no dt).
    msv : dict
        Rotor (:data:`MSV_KEYS`) -> mean squared rotor speed, (rad/s)^2.
    max_tilt_deg : float
        Largest tilt arccos(cos Phi cos Theta) over the samples, deg (0 without samples,
        when the MSV values are NaN).

    Examples
    --------
    >>> import numpy as np
    >>> state = np.zeros((2, 16)); state[:, 12:16] = 100.0; state[1, 6] = np.pi / 3
    >>> m = FlightMetrics.of_record(np.ones((2, 3)), np.zeros((2, 3)), state)
    >>> m.ise["x"], m.ise["phi"], m.msv["omega1"], round(m.max_tilt_deg, 9)
    (2.0, 1.0966227112321507, 10000.0, 60.0)
    """

    ise: dict[str, float]
    msv: dict[str, float]
    max_tilt_deg: float

    @classmethod
    def of_record(
        cls,
        position_command: NDArray[np.float64],
        attitude_command: NDArray[np.float64],
        state: NDArray[np.float64],
    ) -> FlightMetrics:
        """The metrics of a recorded flight (the definitions above, in NumPy).

        Parameters
        ----------
        position_command : ndarray, shape (K, 3)
            zeta_c per sample, m.
        attitude_command : ndarray, shape (K, 3)
            eta_c per sample, rad.
        state : ndarray, shape (K, 16)
            The vehicle state per sample (position in columns 0-2, m; attitude in 6-8,
            rad; rotor speeds in 12-15, rad/s).

        Returns
        -------
        FlightMetrics
        """
        e_pos = _column_sums(position_command - state[:, 0:3])
        e_att = _column_sums(attitude_command - state[:, 6:9])
        values = [float(v) for v in e_pos] + [float(v) for v in e_att]
        if not state.shape[0]:  # no sample: no mean (NaN, JSON null), no tilt
            return cls(
                dict(zip(ISE_KEYS, values, strict=True)), dict.fromkeys(MSV_KEYS, math.nan), 0.0
            )
        c = np.cos(state[:, 6]) * np.cos(state[:, 7])
        return cls(
            ise=dict(zip(ISE_KEYS, values, strict=True)),
            msv=msv(state[:, 12:16]),
            max_tilt_deg=float(np.degrees(np.arccos(np.clip(np.min(c), -1.0, 1.0)))),
        )
