"""Prediction with polynomial basis functions (paper eqs. 13-20 and 41-47).

The future input over the horizon is a polynomial in time,
``u^(k+j|k) = sum_p mu_p(k) (j dt)^p`` for ``p = 0 .. N-1``, and the predicted output is
``y^(k+i|k) = C A^i x(k) + sum_p beta_p(i) mu_p`` with

    beta_p(i) = sum_{j=0}^{i-1} C A^(i-1-j) B (j dt)^p                        (13)-(15)

(the printed eq. 12 has the power ``j-1``; it must be ``i-j`` as in eq. 11). The same
construction with ``S`` in place of ``C`` gives gamma (eqs. 41-43).
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise
from typing import cast

import numpy as np
from numpy.typing import NDArray

from rpfc.budget import check_points
from rpfc.errors import DesignError
from rpfc.fields import plain_number

__all__ = [
    "DEFAULT_MAX_CONDITION",
    "basis_matrix",
    "check_coincidence_points",
    "check_time_constant",
    "invert_checked",
    "markov_parameters",
    "points_from_times",
    "power_stack",
    "response_lambda",
]

FloatArray = NDArray[np.float64]

#: Largest accepted condition number of beta or gamma (2-norm). Above it the inverse
#: loses more than about 12 of 16 significant digits.
DEFAULT_MAX_CONDITION = 1e12


def check_coincidence_points(
    points: Sequence[int] | NDArray[np.integer], name: str, count: int | None = None
) -> tuple[int, ...]:
    """Validate coincidence points: positive integers (samples), strictly increasing.

    Parameters
    ----------
    points : sequence of int
        Sample offsets ``i_1 < i_2 < ... < i_N`` from the current step.
    name : str
        Parameter name for the error message.
    count : int, optional
        Required number of points (the number of basis functions), if fixed.

    Returns
    -------
    tuple of int

    Raises
    ------
    DesignError
        If the points are not positive integers, not strictly increasing, or their
        number differs from ``count``.

    Examples
    --------
    >>> check_coincidence_points([80, 90, 150], "coincidence_points")
    (80, 90, 150)
    """
    if isinstance(points, (str, bytes)) or not hasattr(points, "__len__"):
        raise DesignError(f"{name} must be a sequence of positive integers, got {points!r}")
    values: list[int] = []
    for p in points:
        if isinstance(p, (bool, np.bool_)):
            raise DesignError(f"{name} must be positive integers (samples), got {tuple(points)!r}")
        if isinstance(p, (int, np.integer)) or (
            isinstance(p, (float, np.floating)) and float(p).is_integer()
        ):
            v = int(p)
        else:
            raise DesignError(
                f"{name} must be positive integers (numbers of samples), got {tuple(points)!r}"
            )
        if v <= 0:
            raise DesignError(
                f"{name} must be positive integers (numbers of samples), got {tuple(points)!r}"
            )
        values.append(v)
    if not values:
        raise DesignError(f"{name} must hold at least one point, got {tuple(points)!r}")
    if count is not None and len(values) != count:
        raise DesignError(
            f"{name} must hold {count} point(s) (one per basis function), got {len(values)}"
        )
    if any(b <= a for a, b in pairwise(values)):
        raise DesignError(f"{name} must be strictly increasing, got {tuple(values)!r}")
    return tuple(values)


def check_time_constant(value: float | None, name: str) -> float:
    """Validate a time constant in seconds (finite, > 0).

    Examples
    --------
    >>> check_time_constant(0.2, "time_constant")
    0.2
    """
    v = plain_number(value)
    if v is None or not np.isfinite(v) or v <= 0.0:
        raise DesignError(f"{name} must be a positive number of seconds, got {value!r}")
    return v


def response_lambda(points: Sequence[int], dt: float, time_constant: float) -> FloatArray:
    """``lambda(i) = 1 - exp(-i dt / T)`` at each point (eq. 18, and eq. 45 with T_sigma).

    Examples
    --------
    >>> response_lambda([1, 2], 1.0, 1.0).round(4).tolist()
    [0.6321, 0.8647]
    """
    i = np.asarray(points, dtype=float)
    return np.asarray(1.0 - np.exp(-i * dt / time_constant), dtype=np.float64)


#: Up to this many samples the Markov parameters are computed step by step; beyond, by
#: vectorised doubling (equal to round-off, much faster).
SEQUENTIAL_MARKOV = 100_000


def markov_parameters(M: FloatArray, A: FloatArray, B: FloatArray, count: int) -> FloatArray:
    """``H[q] = M A^q B`` for ``q = 0 .. count-1`` as an array of shape (count, r, m).

    Examples
    --------
    >>> H = markov_parameters(np.eye(1), np.array([[2.0]]), np.eye(1), 3)
    >>> H.ravel().tolist()
    [1.0, 2.0, 4.0]
    """
    if count <= SEQUENTIAL_MARKOV:  # one product per step (the designs' exact numerics)
        H = np.empty((count, M.shape[0], B.shape[1]))
        AqB = np.array(B, dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):  # refused by singular_values
            for q in range(count):
                H[q] = M @ AqB
                AqB = A @ AqB
        return H
    # A^q B for q < count by doubling: [G; A^k G] with k = len(G), vectorised (the loop
    # above over a horizon of millions of samples took minutes).
    G = np.array(B, dtype=float)[None]
    Ak = np.array(A, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):  # refused by singular_values
        while G.shape[0] < count:
            G = np.concatenate([G, np.einsum("ij,qjm->qim", Ak, G[: count - G.shape[0]])])
            Ak = Ak @ Ak
        return np.asarray(np.einsum("ri,qim->qrm", M, G[:count]), dtype=np.float64)


def power_stack(M: FloatArray, A: FloatArray, points: Sequence[int]) -> FloatArray:
    """Stack ``[M A^i_1; M A^i_2; ...]`` (the free-response rows of eqs. 19 and 46).

    Examples
    --------
    >>> power_stack(np.eye(1), np.array([[2.0]]), [1, 3]).ravel().tolist()
    [2.0, 8.0]
    """
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow: refused with beta's
        rows = [M @ np.linalg.matrix_power(A, int(i)) for i in points]
    return np.vstack(rows)


def basis_matrix(
    M: FloatArray,
    A: FloatArray,
    B: FloatArray,
    points: Sequence[int],
    dt: float,
    name: str = "coincidence_points",
) -> FloatArray:
    """The square basis matrix beta (eq. 20) or gamma (eq. 47).

    Block ``(j, p)`` is ``sum_{l=0}^{i_j - 1} M A^(i_j - 1 - l) B (l dt)^p`` for the
    ``j``-th point and basis order ``p = 0 .. N-1`` (``0^0 = 1``).

    Parameters
    ----------
    M : ndarray, shape (r, n)
        Output map: ``C`` for beta, ``S`` for gamma.
    A, B : ndarray
        Model matrices.
    points : sequence of int
        The N coincidence points.
    dt : float
        Sampling time.
    name : str, optional
        The points' parameter name, for a refusal over the memory budget.

    Returns
    -------
    ndarray, shape (N r, N m)

    Raises
    ------
    ResourceBudgetError
        If the last point needs more memory than the budget (:mod:`rpfc.budget`).

    Examples
    --------
    Integrator ``x+ = x + u``: ``beta_0(i) = i`` and ``beta_1(i) = sum_l l = i(i-1)/2``.

    >>> basis_matrix(np.eye(1), np.eye(1), np.eye(1), [2, 4], 1.0).tolist()
    [[2.0, 1.0], [4.0, 6.0]]
    """
    N = len(points)
    r, m = M.shape[0], B.shape[1]
    check_points(max(points), r, m, N, name, states=A.shape[0])
    H = markov_parameters(M, A, B, max(points))
    beta = np.empty((N * r, N * m))
    orders = np.arange(N)
    for j, i in enumerate(points):
        lags = np.arange(i) * dt  # l dt for l = 0 .. i-1
        weights = lags[:, None] ** orders[None, :]  # (i, N), 0**0 = 1
        H_rev = H[i - 1 :: -1] if i > 0 else H[:0]  # H[i-1-l] for l = 0 .. i-1
        block = np.einsum("lrm,lp->rpm", H_rev, weights)  # (r, N, m)
        beta[j * r : (j + 1) * r, :] = block.reshape(r, N * m)
    return beta


def singular_values(matrix: FloatArray, name: str) -> FloatArray:
    """The singular values of ``matrix``, refusing one with a NaN or an infinity (the
    model's numbers overflowed) before LAPACK sees it.

    Examples
    --------
    >>> singular_values(np.diag([3.0, 4.0]), "beta").tolist()
    [4.0, 3.0]
    >>> singular_values(np.array([[np.inf]]), "beta")
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: beta has non-finite entries: the plant's numbers overflow ...
    """
    if not np.all(np.isfinite(matrix)):
        raise DesignError(
            f"{name} has non-finite entries: the plant's numbers overflow in double "
            "precision (it holds the powers of A up to the last coincidence point): choose "
            "earlier coincidence points, or scale A, B, C or S to moderate magnitudes"
        )
    return np.asarray(np.linalg.svd(matrix, compute_uv=False), dtype=np.float64)


def invert_checked(
    matrix: FloatArray,
    name: str,
    points_name: str,
    points: Sequence[int],
    max_condition: float = DEFAULT_MAX_CONDITION,
    dt: float | None = None,
) -> tuple[FloatArray, float]:
    """Invert beta or gamma, refusing singular or ill-conditioned matrices (the message
    gives the points' times when the sampling period ``dt`` (s) is given: a dt far too
    small or large for the plant shows there).

    Returns
    -------
    inverse : ndarray
    condition : float
        The 2-norm condition number.

    Raises
    ------
    DesignError
        Naming the matrix, its condition number and the points to change.

    Examples
    --------
    >>> inv, cond = invert_checked(np.diag([1.0, 2.0]), "beta", "coincidence_points", [1, 2])
    >>> cond
    2.0
    """
    s = singular_values(matrix, name)
    cond = float(s[0] / s[-1]) if s[-1] > 0.0 else float("inf")
    if not np.isfinite(cond) or cond > max_condition:
        span = ""
        if dt is not None and len(points):
            first, last = points[0] * dt, points[-1] * dt
            span = (
                f" (they span {first:.4g} to {last:.4g} s at dt = {dt:g} s; the plant's "
                "responses must differ between them)"
            )
        raise DesignError(
            f"{name} is singular or ill-conditioned (condition number {cond:.3g} > "
            f"{max_condition:.0e}) for {points_name}={tuple(points)!r}; spread the points "
            f"further apart or change their number{span}"
        )
    return cast(FloatArray, np.linalg.inv(matrix)), cond


def points_from_times(
    points: Sequence[int] | NDArray[np.integer] | None,
    times: Sequence[float] | None,
    dt: float,
    name: str,
) -> Sequence[int] | NDArray[np.integer]:
    """Coincidence points in samples from ``points`` or from ``times`` (s), exactly one given.

    A time must fall on a sample: ``t / dt`` within 1e-9 of an integer.

    Parameters
    ----------
    points : sequence of int or None
        Points in samples.
    times : sequence of float or None
        The same points in seconds.
    dt : float
        Sampling time, s.
    name : str
        Parameter name of the points (``coincidence_points``); the times are named
        ``coincidence_times`` (``points`` replaced by ``times``).

    Raises
    ------
    DesignError
        Both or neither given, or a time off the sample grid.

    Examples
    --------
    >>> points_from_times(None, [0.8, 0.9, 1.5], 0.01, "coincidence_points")
    (80, 90, 150)
    >>> points_from_times(None, [0.015], 0.01, "coincidence_points")
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: coincidence_times[0] = 0.015 s is not on a sample (dt = 0.01 s)
    """
    tname = name.replace("points", "times")
    if times is None:
        if points is None:
            raise DesignError(
                f"{name} must be a sequence of positive integers (samples), "
                f"or give {tname} (s); got None"
            )
        return points
    if points is not None:
        raise DesignError(f"give {name} (samples) or {tname} (s), not both")
    if isinstance(times, (str, bytes)) or not hasattr(times, "__len__"):
        raise DesignError(f"{tname} must be a sequence of times in s, got {times!r}")
    out: list[int] = []
    for i, t in enumerate(times):
        if isinstance(t, bool):
            raise DesignError(f"{tname}[{i}] must be a number of seconds, got {t!r}")
        try:
            ratio = float(t) / dt
        except (TypeError, ValueError) as exc:
            raise DesignError(f"{tname}[{i}] must be a number of seconds, got {t!r}") from exc
        k = round(ratio) if np.isfinite(ratio) else 0
        if not np.isfinite(ratio) or abs(ratio - k) > 1e-9 * max(1.0, abs(ratio)):
            raise DesignError(f"{tname}[{i}] = {t} s is not on a sample (dt = {dt} s)")
        out.append(int(k))
    return tuple(out)
