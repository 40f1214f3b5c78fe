"""Predictive Functional Control: offline design and the online law (eqs. 16-22).

Offline, :func:`design_pfc` computes beta (eq. 20), its inverse and the stacked free
response ``[C A^i_1; ...]``. Online, :func:`pfc_step` evaluates eqs. 17, 21 and 22:

    r   = (yc - y) lambda(i_j)                    stacked over the N points   (17)
    mu  = beta^-1 ( r - [C A^i_j] x + [y; ...; y] )                           (21)
    u   = I_u mu = mu_0                                                       (22)

Because the law is linear it equals ``u = Kx x + Kc yc`` with the closed-form gains
``Kx = I_u beta^-1 [C (1 - lambda_j) - C A^i_j]_j`` and ``Kc = I_u beta^-1 [lambda_j I]_j``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.control.augmented import warn_unless_stable
from rpfc.control.basis import (
    DEFAULT_MAX_CONDITION,
    basis_matrix,
    check_coincidence_points,
    check_time_constant,
    invert_checked,
    points_from_times,
    power_stack,
    response_lambda,
)
from rpfc.control.constraints import InputLimits, InputLimitsLike, check_input_limits, constrain
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = [
    "PFCDesign",
    "PFCState",
    "check_input_reaches_output",
    "check_vector",
    "design_pfc",
    "pfc_step",
]

FloatArray = NDArray[np.float64]


def _frozen(a: ArrayLike) -> FloatArray:
    arr = np.array(a, dtype=np.float64)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class PFCDesign:
    """Every offline matrix of a PFC design (immutable).

    Attributes
    ----------
    model : DiscreteModel
        The prediction model.
    coincidence_points : tuple of int
        ``i_1 < ... < i_N`` in samples; N is also the number of basis functions.
    time_constant : float
        T of the reference trajectory, s (eq. 18).
    lam : ndarray, shape (N,)
        ``lambda(i_j) = 1 - exp(-i_j dt / T)``.
    beta, beta_inv : ndarray, shape (N m, N m)
        Basis matrix (eq. 20) and its inverse.
    beta_condition : float
        2-norm condition number of beta.
    free_response : ndarray, shape (N m, n)
        ``[C A^i_1; ...; C A^i_N]``.
    input_rows : ndarray, shape (m, N m)
        ``I_u beta^-1`` (eq. 22): the rows of beta^-1 that give mu_0.
    Kx : ndarray, shape (m, n)
        State gain of the equivalent linear law.
    Kc : ndarray, shape (m, m)
        Command gain of the equivalent linear law.
    input_limits : InputLimits or None
        Box and rate bounds of u (:mod:`rpfc.control.constraints`); None: unbounded.

    Examples
    --------
    >>> from rpfc import DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_pfc(m, (80, 90, 150), 0.2)
    >>> d.beta.shape, d.free_response.shape, d.input_rows.shape
    ((3, 3), (3, 2), (1, 3))
    >>> d.lam.round(4).tolist()  # 1 - exp(-i dt / T) at i = 80, 90, 150
    [0.9817, 0.9889, 0.9994]
    >>> d.Kx[0, 0] = 0.0
    Traceback (most recent call last):
    ...
    ValueError: assignment destination is read-only
    """

    model: DiscreteModel
    coincidence_points: tuple[int, ...]
    time_constant: float
    lam: FloatArray
    beta: FloatArray
    beta_inv: FloatArray
    beta_condition: float
    free_response: FloatArray
    input_rows: FloatArray
    Kx: FloatArray
    Kc: FloatArray
    input_limits: InputLimits | None = None

    #: PFC has no sliding part (see :class:`~rpfc.control.law.LoopLaw`).
    records_sliding: ClassVar[bool] = False

    def initial_state(self, x0: ArrayLike) -> PFCState:
        """The (empty) state after a reset; ``x0``, shape (n,), is only validated.

        Parameters
        ----------
        x0 : array_like, shape (n,)
            The measured state at the reset, in the model's units.

        Returns
        -------
        PFCState
            The state the first :meth:`step` takes.
        """
        check_vector(x0, self.model.n, "x0")
        return PFCState()

    def step(
        self, state: PFCState | None, x: ArrayLike, yc: ArrayLike, *, check: bool = True
    ) -> tuple[FloatArray, PFCState]:
        """One step of the law: :func:`pfc_step`.

        Parameters
        ----------
        state : PFCState
            What the last step (or :meth:`initial_state`) returned.
        x : array_like, shape (n,)
            The measured state x(k).
        yc : array_like, shape (m,)
            The command yc(k).
        check : bool, optional
            False skips validating the shapes and finiteness of ``x`` and ``yc``.

        Returns
        -------
        u : ndarray, shape (m,)
            The input u(k), in the model's input units.
        state : PFCState
            The new state.
        """
        return pfc_step(self, state, x, yc, check=check)


@dataclass(frozen=True)
class PFCState:
    """PFC has no internal state; this record keeps the step signature uniform.

    With input limits it carries the constrained input of the last step (for the rate
    bound) and its active channels; without them both are None. They take no part in
    equality.

    Attributes
    ----------
    u : ndarray, shape (m,) or None
        Constrained input of the last step.
    active : ndarray of bool, shape (m,) or None
        Channels where the bounds changed the input.

    Examples
    --------
    :func:`pfc_step` hands the state back unchanged:

    >>> from rpfc import DiscreteModel
    >>> d = design_pfc(DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0), [1], 1.0)
    >>> u, state = pfc_step(d, PFCState(), [0.0], [1.0])
    >>> state == PFCState(), u.round(4).tolist()
    (True, [0.6321])
    """

    u: FloatArray | None = field(default=None, compare=False, repr=False)
    active: NDArray[np.bool_] | None = field(default=None, compare=False, repr=False)


def design_pfc(
    model: DiscreteModel,
    coincidence_points: Sequence[int] | None = None,
    time_constant: float | None = None,
    *,
    coincidence_times: Sequence[float] | None = None,
    basis_functions: int | None = None,
    max_condition: float = DEFAULT_MAX_CONDITION,
    warn_unstable: bool = True,
    input_limits: InputLimitsLike = None,
) -> PFCDesign:
    """Design a PFC controller offline (eqs. 13-22).

    Parameters
    ----------
    model : DiscreteModel
        Square discrete plant.
    coincidence_points : sequence of int
        Strictly increasing sample offsets (samples); their number N is the number of
        polynomial basis functions (orders 0 .. N-1). The paper uses 3.
    time_constant : float
        Reference-trajectory time constant T in seconds (> 0).
    coincidence_times : sequence of float, optional
        The coincidence points in seconds instead (each a multiple of ``model.dt``);
        give either these or ``coincidence_points``.
    basis_functions : int, optional
        If given, the required number of points (a consistency check).
    max_condition : float, optional
        Largest accepted condition number of beta (dimensionless).
    warn_unstable : bool, optional
        Emit :class:`~rpfc.UnstableDesignWarning` if ``A + B Kx`` is not STABLE
        (spectral radius not below ``1 - MARGINAL_TOLERANCE``); the warning points at
        the caller's line.
    input_limits : InputLimits, (lower, upper) or mapping, optional
        Bounds of u (:func:`~rpfc.control.constraints.check_input_limits`); the step
        then returns the constrained input. Default None: unbounded (the paper).

    Returns
    -------
    PFCDesign

    Raises
    ------
    DesignError
        Invalid points, time constant, a plant whose input does not move its output
        (:func:`check_input_reaches_output`) or an ill-conditioned beta.

    Examples
    --------
    >>> from rpfc import DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_pfc(m, (80, 90, 150), 0.2)
    >>> d.Kx.shape, d.Kc.shape
    ((1, 2), (1, 1))
    """
    if not isinstance(model, DiscreteModel):
        raise DesignError(f"model must be a DiscreteModel, got {type(model).__name__}")
    points = check_coincidence_points(
        points_from_times(coincidence_points, coincidence_times, model.dt, "coincidence_points"),
        "coincidence_points",
        basis_functions,
    )
    T = check_time_constant(time_constant, "time_constant")
    A, B, C, dt, m = model.A, model.B, model.C, model.dt, model.m
    limits = check_input_limits(input_limits, m)
    check_input_reaches_output(model)
    beta = basis_matrix(C, A, B, points, dt)
    beta_inv, cond = invert_checked(beta, "beta", "coincidence_points", points, max_condition, dt)
    lam = response_lambda(points, dt, T)
    free = power_stack(C, A, points)
    rows = beta_inv[:m, :]  # I_u beta^-1
    N = len(points)
    # Closed-form gains: mu = beta^-1 ( kron(lam, yc - Cx) - free x + kron(1, C x) )
    Wx = np.vstack([(1.0 - lam[j]) * C - free[j * m : (j + 1) * m] for j in range(N)])
    Kx = rows @ Wx
    Kc = rows @ np.kron(lam.reshape(-1, 1), np.eye(m))
    design = PFCDesign(
        model=model,
        coincidence_points=points,
        time_constant=T,
        lam=_frozen(lam),
        beta=_frozen(beta),
        beta_inv=_frozen(beta_inv),
        beta_condition=cond,
        free_response=_frozen(free),
        input_rows=_frozen(rows),
        Kx=_frozen(Kx),
        Kc=_frozen(Kc),
        input_limits=limits,
    )
    if warn_unstable:
        warn_unless_stable(
            A + B @ Kx,
            "PFC closed loop A + B Kx",
            f" for coincidence_points={points}, time_constant={T}",
        )
    return design


def check_input_reaches_output(model: DiscreteModel) -> None:
    """Refuse a plant whose input (or a combination of its inputs) never moves its output.

    The test is on the Markov parameters ``C A^k B``, k = 0 .. n - 1 (stacked, n m x m):
    if their rank is below m, some input direction v gives ``C A^k B v = 0`` for every k
    (Cayley-Hamilton: for every k >= 0), so the step response is zero at every
    coincidence point and beta is singular whatever the points. The rank uses numpy's
    tolerance, ``max(n m, m) * eps * sigma_max`` (a zero stack has rank 0).

    Raises
    ------
    DesignError
        Naming the cause: B is zero, C is zero, or the input direction without effect.

    Examples
    --------
    >>> from rpfc import DiscreteModel
    >>> check_input_reaches_output(DiscreteModel([[1, 0.01], [0, 1]], [[0], [0]], [[1, 0]], 0.01))
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: the input has no effect on the plant: B is all zero; ...
    """
    A, B, C, m = model.A, model.B, model.C, model.m
    fix = (
        "no choice of coincidence points can help (beta would be singular); check B and C "
        "(the input must move the output)"
    )
    if not np.any(B):
        raise DesignError(f"the input has no effect on the plant: B is all zero; {fix}")
    if not np.any(C):
        raise DesignError(f"the output sees nothing of the plant: C is all zero; {fix}")
    markov, power = [], B
    for _ in range(A.shape[0]):
        markov.append(C @ power)
        power = A @ power
    stack = np.vstack(markov)
    rank = int(np.linalg.matrix_rank(stack))
    if rank < m:
        v = np.linalg.svd(stack)[2][-1]
        v = v / v[np.argmax(np.abs(v))]
        where = "the input" if m == 1 else f"the input direction u = {np.round(v, 4).tolist()}"
        raise DesignError(
            f"{where} has no effect on the output: the Markov parameters C A^k B (k = 0 .. "
            f"{A.shape[0] - 1}) have rank {rank} < {m} inputs, so the step response is zero "
            f"at every coincidence point (an uncontrollable or unobservable channel); {fix}"
        )


def check_vector(value: ArrayLike, size: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float vector of length ``size``, or raise DesignError.

    Examples
    --------
    >>> check_vector([1, 2], 2, "x").tolist()
    [1.0, 2.0]
    """
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{name} must be a numeric vector of length {size}") from exc
    if v.shape != (size,):
        raise DesignError(f"{name} must have shape ({size},), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise DesignError(f"{name} has non-finite entries: {v.tolist()}")
    return v


def pfc_step(
    design: PFCDesign,
    state: PFCState | None,
    x: ArrayLike,
    yc: ArrayLike,
    *,
    check: bool = True,
) -> tuple[FloatArray, PFCState]:
    """One PFC step, eqs. 17, 21, 22 (pure function).

    Parameters
    ----------
    design : PFCDesign
    state : PFCState or None
        Unused (PFC is memoryless); returned unchanged.
    x : array_like, shape (n,)
        Measured state x(k).
    yc : array_like, shape (m,)
        Command yc(k).
    check : bool, optional
        Validate shapes and finiteness (default). Hot loops that already
        validated their inputs may pass False.

    Returns
    -------
    u : ndarray, shape (m,)
        The input; with ``design.input_limits`` the constrained input.
    state : PFCState
        Unchanged without input limits; else the constrained input and the active
        channels of this step.

    Examples
    --------
    >>> from rpfc import DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_pfc(m, (80, 90, 150), 0.2)
    >>> u, _ = pfc_step(d, None, [0.0, 0.0], [1.0])
    >>> bool(np.allclose(u, d.Kc @ [1.0]))
    True
    """
    model = design.model
    if check:
        x = check_vector(x, model.n, "x")
        yc = check_vector(yc, model.m, "yc")
    else:
        x = np.asarray(x, dtype=np.float64)
        yc = np.asarray(yc, dtype=np.float64)
    y = model.C @ x
    N = len(design.coincidence_points)
    r = np.outer(design.lam, yc - y).ravel()  # (17) stacked over the points
    rhs = r - design.free_response @ x + np.tile(y, N)  # (21)
    u = design.input_rows @ rhs  # (22) u = I_u mu
    if design.input_limits is not None:
        prev = state.u if state is not None else None
        uc, active = constrain(design.input_limits, u, prev, model.dt)
        return uc, PFCState(u=uc, active=active)
    return u, state if state is not None else PFCState()
