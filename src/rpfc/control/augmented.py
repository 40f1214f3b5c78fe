"""The RPFC closed loop on ``[x; z]`` as plain matrices (paper eqs. 50-53).

    Ae = [A, 0; S (A - I), I],   Be = [B, B; S B, 0]                             (50)
    Fe = [Kx, 0; Ksigma S, -Ksigma]                                               (51)

so that ``[x; z](k+1) = (Ae + Be Fe) [x; z](k)`` with ``yc = 0`` (52), stable iff every
eigenvalue has magnitude below 1 (53). :func:`~rpfc.control.rpfc.design_rpfc` uses these
to warn about an unstable design, :func:`~rpfc.control.stability.closed_loop` to report.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

from rpfc.errors import DesignError, UnstableDesignWarning, caller_stacklevel

__all__ = [
    "MARGINAL_TOLERANCE",
    "VERDICTS",
    "augmented_matrices",
    "spectral_radius",
    "stability_verdict",
    "warn_unless_stable",
]

FloatArray = NDArray[np.float64]


def augmented_matrices(
    A: FloatArray, B: FloatArray, S: FloatArray, Kx: FloatArray, Ksigma: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``Ae``, ``Be`` (eq. 50) and ``Fe`` (eq. 51) from the model, S and the gains.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
    S : ndarray, shape (m, n)
        Switching matrix of ``sigma = S x - z``.
    Kx : ndarray, shape (m, n)
        State gain of u0.
    Ksigma : ndarray, shape (m, m)
        ``u1 = Ksigma sigma``.

    Returns
    -------
    Ae : ndarray, shape (n + m, n + m)
    Be : ndarray, shape (n + m, 2 m)
    Fe : ndarray, shape (2 m, n + m)

    Examples
    --------
    A scalar plant ``x+ = x + u`` with ``S = 1``, ``Kx = -0.5``, ``Ksigma = -1``:

    >>> one = np.eye(1)
    >>> Ae, Be, Fe = augmented_matrices(one, one, one, -0.5 * one, -one)
    >>> Ae.tolist(), Be.tolist(), Fe.tolist()
    ([[1.0, 0.0], [0.0, 1.0]], [[1.0, 1.0], [1.0, 0.0]], [[-0.5, 0.0], [-1.0, 1.0]])
    """
    n, m = B.shape
    Ae = np.block([[A, np.zeros((n, m))], [S @ (A - np.eye(n)), np.eye(m)]])
    Be = np.block([[B, B], [S @ B, np.zeros((m, m))]])
    Fe = np.block([[Kx, np.zeros((m, m))], [Ksigma @ S, -Ksigma]])
    return Ae, Be, Fe


def spectral_radius(matrix: FloatArray) -> float:
    """Largest eigenvalue magnitude of a square matrix.

    Examples
    --------
    >>> spectral_radius(np.array([[0.5, 1.0], [0.0, -0.8]]))
    0.8
    """
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))


#: Default tolerance of the stability verdict: a spectral radius within this distance of
#: 1 is MARGINAL (a pole at ``|z| = 1 - 1e-6`` decays with a time constant of 1e6 samples).
MARGINAL_TOLERANCE = 1e-6

#: The verdicts of :func:`stability_verdict`, in order of severity.
VERDICTS = ("STABLE", "MARGINAL", "UNSTABLE")


def stability_verdict(rho: float, tolerance: float = MARGINAL_TOLERANCE) -> str:
    """STABLE (``rho < 1 - tol``), MARGINAL (``|rho - 1| <= tol``) or UNSTABLE (``rho > 1 + tol``).

    Parameters
    ----------
    rho : float
        Spectral radius of the closed-loop matrix.
    tolerance : float, optional
        Half-width of the MARGINAL band around 1 (dimensionless, >= 0).

    Examples
    --------
    >>> stability_verdict(0.99), stability_verdict(1.0 + 1e-12), stability_verdict(1.01)
    ('STABLE', 'MARGINAL', 'UNSTABLE')
    """
    tol = float(tolerance)
    if not np.isfinite(tol) or tol < 0.0:
        raise DesignError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
    if not np.isfinite(rho) or rho > 1.0 + tol:
        return "UNSTABLE"
    if rho >= 1.0 - tol:
        return "MARGINAL"
    return "STABLE"


def warn_unless_stable(matrix: FloatArray, what: str, detail: str = "") -> None:
    """Emit :class:`~rpfc.errors.UnstableDesignWarning` unless ``matrix`` is STABLE.

    ``what`` opens the message (``"PFC closed loop A + B Kx"``), ``detail`` ends it; the
    warning points at the first caller outside rpfc (:func:`~rpfc.errors.caller_stacklevel`).
    """
    rho = spectral_radius(matrix)
    verdict = stability_verdict(rho)
    if verdict == "STABLE":
        return
    how = (
        f"unstable (spectral radius {rho:.6g} >= 1)"
        if verdict == "UNSTABLE"
        else f"marginal (spectral radius {rho:.6g} within {MARGINAL_TOLERANCE:g} of 1)"
    )
    warnings.warn(f"{what} is {how}{detail}", UnstableDesignWarning, stacklevel=caller_stacklevel())
