"""Design of the switching matrix S (the hypersurface ``S x = 0``).

The paper uses ``S = [I, 10 I]`` and cites eigenvalue placement and LQ design without
giving a method. This module implements the standard regular-form method for sliding
surfaces of Edwards & Spurgeon, *Sliding Mode Control: Theory and Applications*
(Taylor & Francis, 1998), ch. 3-4 (also Utkin & Yang, 1978), in discrete time:

1. An orthogonal ``T`` (from the QR factorisation of B) puts the model in regular form,
   ``T B = [0; B2]`` with ``B2`` (m x m) invertible, ``T x = [x1; x2]``, ``x1`` in R^(n-m).
2. On the surface ``x2 = -K x1``, the reduced (sliding) dynamics are
   ``x1(k+1) = (A11 - A12 K) x1(k)``: ``(A11, A12)`` plays the role of a plant with
   input ``x2``.
3. ``K`` comes from pole placement (:func:`scipy.signal.place_poles`) or from the
   discrete LQ problem on ``(A11, A12)`` with weights ``Q`` partitioned in the new
   coordinates (:func:`scipy.linalg.solve_discrete_are`), Edwards & Spurgeon §4.2.2.
4. ``S = [K, I_m] T`` (any invertible left factor gives the same surface).

The sliding dynamics of the result are returned by :func:`sliding_dynamics`, whose
eigenvalues are the placed poles.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.control.basis import singular_values
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel, as_matrix

__all__ = [
    "paper_switching_matrix",
    "regular_form",
    "sliding_dynamics",
    "switching_matrix_lq",
    "switching_matrix_place",
]

FloatArray = NDArray[np.float64]


def paper_switching_matrix(m: int = 3, weight: float = 10.0) -> FloatArray:
    """The paper's ``S = [I_m, weight I_m]`` (Tables 2 and 3) for ``x = [y; y_dot]``.

    Parameters
    ----------
    m : int, optional
        The number of outputs (3 for each quadrotor loop).
    weight : float, optional
        The weight of the rates, s (10 in the paper).

    Returns
    -------
    ndarray, shape (m, 2 m)
        S.

    Examples
    --------
    >>> paper_switching_matrix(1).tolist()
    [[1.0, 10.0]]
    """
    return np.hstack([np.eye(m), weight * np.eye(m)])


def regular_form(model: DiscreteModel) -> tuple[FloatArray, FloatArray]:
    """Orthogonal ``T`` with ``T B = [0; B2]`` and the transformed ``T A T'``.

    Raises
    ------
    DesignError
        If B does not have full column rank.

    Examples
    --------
    >>> m = DiscreteModel([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [[1.0, 0.0]], 0.1)
    >>> T, Ar = regular_form(m)
    >>> bool(np.allclose((T @ m.B)[0], 0.0))
    True
    """
    m = model.m
    singular_values(model.B, "B")
    if np.linalg.matrix_rank(model.B) < m:
        raise DesignError("B must have full column rank to design a switching surface")
    Q, _ = np.linalg.qr(model.B, mode="complete")
    # Q = [Q1 Q2] with range(Q1) = range(B); T = [Q2'; Q1'] puts B in the last m rows.
    T = np.vstack([Q[:, m:].T, Q[:, :m].T])
    return T, T @ model.A @ T.T


def _surface_from_gain(T: FloatArray, K: FloatArray, m: int) -> FloatArray:
    return np.hstack([K, np.eye(m)]) @ T


def switching_matrix_place(model: DiscreteModel, poles: ArrayLike) -> FloatArray:
    """S whose sliding dynamics have the given discrete-time poles.

    Parameters
    ----------
    model : DiscreteModel
    poles : array_like, length n - m
        Desired eigenvalues (z-plane, ``|z| < 1``) of the reduced dynamics on S x = 0.
        For continuous-time poles ``s``, pass ``exp(s dt)``.

    Returns
    -------
    ndarray, shape (m, n)

    Examples
    --------
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> S = switching_matrix_place(m, [np.exp(-0.1 * 0.01)])
    >>> bool(np.allclose(np.linalg.eigvals(sliding_dynamics(m, S)), np.exp(-0.001)))
    True
    """
    import scipy.signal  # here, not at import: the declarations load no scipy

    n, m = model.n, model.m
    p = np.atleast_1d(np.asarray(poles, dtype=complex))
    if p.shape != (n - m,):
        raise DesignError(f"poles must hold n - m = {n - m} values, got {p.size}")
    if not np.all(np.isfinite(p)):
        raise DesignError(f"poles must be finite numbers, got {p.tolist()}")
    if np.any(np.abs(p) >= 1.0):
        raise DesignError(f"poles must lie inside the unit circle (|z| < 1), got {p.tolist()}")
    T, Ar = regular_form(model)
    A11, A12 = Ar[: n - m, : n - m], Ar[: n - m, n - m :]
    if n - m == 0:
        return _surface_from_gain(T, np.zeros((m, 0)), m)
    try:
        if np.all(p.imag == 0):
            K = scipy.signal.place_poles(A11, A12, p.real).gain_matrix
        else:
            K = scipy.signal.place_poles(A11, A12, p).gain_matrix
    except ValueError as exc:
        raise DesignError(
            f"cannot place poles {p.tolist()} on the sliding dynamics: {exc}"
        ) from exc
    return _surface_from_gain(T, np.real(K), m)


def switching_matrix_lq(
    model: DiscreteModel, Q: ArrayLike | None = None, R: ArrayLike | None = None
) -> FloatArray:
    """S minimising ``sum x' Q x`` on the sliding surface (Edwards & Spurgeon §4.2.2).

    In regular coordinates ``Q`` is partitioned as ``[Q11 Q12; Q21 Q22]``; the reduced
    problem is a discrete LQ problem on ``(A11, A12)`` with the cross term handled by
    the DARE's ``s`` argument. ``R`` adds extra weight on ``x2`` (default 0 beyond Q22).

    Parameters
    ----------
    model : DiscreteModel
    Q : array_like, shape (n, n), optional
        Symmetric positive definite state weight (default identity).
    R : array_like, shape (m, m), optional
        Additional weight on the virtual input ``x2``.

    Returns
    -------
    ndarray, shape (m, n)

    Examples
    --------
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> S = switching_matrix_lq(m)
    >>> bool(np.all(np.abs(np.linalg.eigvals(sliding_dynamics(m, S))) < 1))
    True
    """
    import scipy.linalg  # here, not at import: the declarations load no scipy

    n, m = model.n, model.m
    Qm = np.eye(n) if Q is None else as_matrix(Q, "Q")
    if Qm.shape != (n, n) or not np.allclose(Qm, Qm.T):
        raise DesignError(f"Q must be a symmetric ({n}, {n}) matrix, got shape {Qm.shape}")
    if np.min(np.linalg.eigvalsh(Qm)) <= 0:
        raise DesignError("Q must be positive definite")
    T, Ar = regular_form(model)
    if n - m == 0:
        return _surface_from_gain(T, np.zeros((m, 0)), m)
    A11, A12 = Ar[: n - m, : n - m], Ar[: n - m, n - m :]
    Qt = T @ Qm @ T.T
    Q11, Q12, Q22 = Qt[: n - m, : n - m], Qt[: n - m, n - m :], Qt[n - m :, n - m :]
    R22 = Q22 + (np.zeros((m, m)) if R is None else as_matrix(R, "R"))
    try:
        P = scipy.linalg.solve_discrete_are(A11, A12, Q11, R22, s=Q12)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise DesignError(f"the LQ problem of the sliding dynamics has no solution: {exc}") from exc
    K = np.linalg.solve(R22 + A12.T @ P @ A12, A12.T @ P @ A11 + Q12.T)
    return _surface_from_gain(T, K, m)


def sliding_dynamics(model: DiscreteModel, switching_matrix: ArrayLike) -> FloatArray:
    """The (n-m) x (n-m) reduced dynamics of the model constrained to ``S x = 0``.

    Computed as the equivalent-control closed loop
    ``A - B (S B)^-1 S A`` restricted to the null space of S.

    Parameters
    ----------
    model : DiscreteModel
        The plant (n states, m inputs).
    switching_matrix : array_like, shape (m, n)
        S; ``S B`` must be invertible.

    Returns
    -------
    ndarray, shape (n - m, n - m)
        The sliding dynamics in an orthonormal basis of the null space of S.

    Raises
    ------
    DesignError
        S has the wrong shape or ``S B`` is singular.

    Examples
    --------
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> float(sliding_dynamics(m, [[1.0, 10.0]])[0, 0])  # doctest: +NUMBER
    0.999
    """
    import scipy.linalg  # here, not at import: the declarations load no scipy

    S = as_matrix(switching_matrix, "switching_matrix")
    n, m = model.n, model.m
    if S.shape != (m, n):
        raise DesignError(f"switching_matrix must have shape ({m}, {n}), got {S.shape}")
    SB = S @ model.B
    singular_values(SB, "S B")
    if np.linalg.matrix_rank(SB) < m:
        raise DesignError("S B is singular: S must act on the states the input drives")
    Aeq = model.A - model.B @ np.linalg.solve(SB, S @ model.A)
    N = scipy.linalg.null_space(S)  # (n, n-m), orthonormal
    return N.T @ Aeq @ N
