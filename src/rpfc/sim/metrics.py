"""Performance metrics of the paper (docs/equations.md).

``ISE_l = sum_k e_l(k)^2`` — a plain sum over the samples (no dt), with
``e = [zeta_c - zeta; eta_c - eta]`` (angles in rad); ``MSV_l = mean_k O_l(k)^2`` of the
actual rotor speeds, (rad/s)^2.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["ISE_KEYS", "MSV_KEYS", "ise", "msv"]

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
