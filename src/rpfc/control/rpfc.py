"""Robust Predictive Functional Control (paper eqs. 23-49).

``u = u0 + u1`` (23). ``u0`` is the PFC law of :mod:`rpfc.control.pfc`. ``u1`` drives the
integral-sliding-mode switching function

    sigma(k) = S x(k) - z(k),   z(0) = S x(0)                                   (25)
    z(k+1)   = z(k) + S [ (A - I) x(k) + B u0(k) ]                             (26), (37)

to zero with a second predictive law on ``sigma^(k+i|k) = sigma(k) + sum_p gamma_p(i) nu_p``
(38-43): ``u1 = I_u gamma^-1 [c_j sigma(k)]_j`` (48-49), where ``c_j`` depends on the
reading of the garbled sigma target (eq. 44), see :data:`SIGMA_REFERENCES`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.control.augmented import augmented_matrices, warn_unless_stable
from rpfc.control.basis import (
    DEFAULT_MAX_CONDITION,
    basis_matrix,
    check_coincidence_points,
    check_time_constant,
    invert_checked,
    points_from_times,
    response_lambda,
    singular_values,
)
from rpfc.control.constraints import (
    BACKCALC_GAIN,
    InputLimits,
    InputLimitsLike,
    check_anti_windup,
    check_backcalc,
    check_input_limits,
    constrain,
)
from rpfc.control.pfc import PFCDesign, _frozen, check_vector, design_pfc, pfc_step
from rpfc.errors import ControllerStateError, DesignError
from rpfc.linear import DiscreteModel, as_matrix

__all__ = [
    "SIGMA_REFERENCES",
    "RPFCDesign",
    "RPFCState",
    "design_rpfc",
    "rpfc_initial_state",
    "rpfc_step",
    "sigma_coefficients",
]

FloatArray = NDArray[np.float64]

#: The three readings of the sigma target at the sigma coincidence points (docs/readings.md):
#: ``decay`` sigma exp(-i dt/T_sigma) (natural reading, default for new designs);
#: ``printed`` -lambda_sigma sigma (what eq. 51 prints); ``zero`` 0 (fitted; paper preset).
SIGMA_REFERENCES = ("decay", "printed", "zero")


def sigma_coefficients(reading: str, lam_sigma: FloatArray) -> FloatArray:
    """Coefficients ``c_j`` with ``gamma nu = [c_j sigma(k)]_j`` for a sigma reading.

    Parameters
    ----------
    reading : {"decay", "printed", "zero"}
    lam_sigma : ndarray
        ``lambda_sigma(is_j) = 1 - exp(-is_j dt / T_sigma)``.

    Examples
    --------
    >>> sigma_coefficients("zero", np.array([0.5, 0.9])).tolist()
    [-1.0, -1.0]
    >>> sigma_coefficients("printed", np.array([0.5])).tolist()
    [-1.5]
    """
    if reading == "decay":
        return -lam_sigma
    if reading == "printed":
        return -(1.0 + lam_sigma)
    if reading == "zero":
        return -np.ones_like(lam_sigma)
    raise DesignError(
        f"sigma_reference must be one of {', '.join(map(repr, SIGMA_REFERENCES))}, got {reading!r}"
    )


@dataclass(frozen=True, eq=False)
class RPFCDesign:
    """Every offline matrix of an RPFC design (immutable).

    Attributes
    ----------
    pfc : PFCDesign
        The u0 law (identical to PFC).
    switching_matrix : ndarray, shape (m, n)
        S of ``sigma = S x - z``.
    sigma_coincidence_points : tuple of int
        Points for sigma; their number is the number of basis functions of u1.
    sigma_time_constant : float
        T_sigma, s.
    sigma_reference : str
        One of :data:`SIGMA_REFERENCES`.
    lam_sigma : ndarray
        ``lambda_sigma(is_j)``.
    sigma_coefficients : ndarray
        ``c_j`` of the chosen reading.
    gamma, gamma_inv : ndarray
        Basis matrix of sigma (eq. 47) and its inverse.
    gamma_condition : float
    sigma_input_rows : ndarray, shape (m, Ns m)
        ``I_u gamma^-1``.
    Ksigma : ndarray, shape (m, m)
        ``u1 = Ksigma sigma(k)``, i.e. ``I_u gamma^-1 [c_j I]_j``.
    SAmI : ndarray, shape (m, n)
        ``S (A - I)`` for the z update (37).
    SB : ndarray, shape (m, m)
        ``S B``.
    input_limits : InputLimits or None
        Bounds of u = u0 + u1 (:mod:`rpfc.control.constraints`); None: unbounded.
    anti_windup : str
        One of :data:`~rpfc.control.constraints.ANTI_WINDUP_MODES` ("none": the paper).

    Examples
    --------
    >>> from rpfc import DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_rpfc(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5, "zero")
    >>> d.sigma_coefficients.tolist(), d.gamma.shape
    ([-1.0, -1.0, -1.0], (3, 3))
    >>> d.SB.round(8).tolist()  # S B = 1 * dt^2 / 2 + 10 * dt
    [[0.10005]]
    >>> bool(np.array_equal(d.Kx, d.pfc.Kx))  # u0 is the PFC law
    True
    """

    pfc: PFCDesign
    switching_matrix: FloatArray
    sigma_coincidence_points: tuple[int, ...]
    sigma_time_constant: float
    sigma_reference: str
    lam_sigma: FloatArray
    sigma_coefficients: FloatArray
    gamma: FloatArray
    gamma_inv: FloatArray
    gamma_condition: float
    sigma_input_rows: FloatArray
    Ksigma: FloatArray
    SAmI: FloatArray
    SB: FloatArray
    input_limits: InputLimits | None = None
    anti_windup: str = "none"

    @property
    def model(self) -> DiscreteModel:
        """The prediction model."""
        return self.pfc.model

    @property
    def Kx(self) -> FloatArray:
        """State gain of u0 (same as PFC)."""
        return self.pfc.Kx

    @property
    def Kc(self) -> FloatArray:
        """Command gain of u0 (same as PFC)."""
        return self.pfc.Kc

    #: States carry u0, u1 and sigma (see :class:`~rpfc.control.law.LoopLaw`).
    records_sliding: ClassVar[bool] = True

    def initial_state(self, x0: ArrayLike) -> RPFCState:
        """The state after a reset at ``x0``: :func:`rpfc_initial_state`.

        Parameters
        ----------
        x0 : array_like, shape (n,)
            The measured state at the reset, in the model's units.

        Returns
        -------
        RPFCState
            The state the first :meth:`step` takes.
        """
        return rpfc_initial_state(self, x0)

    def step(
        self, state: RPFCState, x: ArrayLike, yc: ArrayLike, *, check: bool = True
    ) -> tuple[FloatArray, RPFCState]:
        """One step of the law: :func:`rpfc_step`.

        Parameters
        ----------
        state : RPFCState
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
        state : RPFCState
            The new state.
        """
        return rpfc_step(self, state, x, yc, check=check)


@dataclass(frozen=True, eq=False)
class RPFCState:
    """Running state of RPFC.

    Attributes
    ----------
    z : ndarray, shape (m,)
        Auxiliary variable for the next step (z(k+1) after step k; z(0) = S x(0)).
    u0, u1, sigma : ndarray, shape (m,)
        Values computed at the last step (zeros after a reset).
    u : ndarray, shape (m,) or None
        Constrained input of the last step (None without input limits or after a reset).
    active : ndarray of bool, shape (m,) or None
        Channels the bounds changed at the last step ("conditional" holds their sigma).

    Examples
    --------
    >>> from rpfc import DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_rpfc(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    >>> s = rpfc_initial_state(d, [1.0, 2.0])
    >>> s.z.tolist(), s.u0.tolist(), s.sigma.tolist()
    ([21.0], [0.0], [0.0])
    >>> u, s = rpfc_step(d, s, [1.0, 2.0], [0.0])
    >>> bool(np.allclose(u, s.u0 + s.u1)), s.z.shape
    (True, (1,))
    """

    z: FloatArray
    u0: FloatArray
    u1: FloatArray
    sigma: FloatArray
    u: FloatArray | None = None
    active: NDArray[np.bool_] | None = None


def design_rpfc(
    model: DiscreteModel,
    coincidence_points: Sequence[int] | None = None,
    time_constant: float | None = None,
    switching_matrix: ArrayLike | None = None,
    sigma_coincidence_points: Sequence[int] | None = None,
    sigma_time_constant: float | None = None,
    sigma_reference: str = "decay",
    *,
    coincidence_times: Sequence[float] | None = None,
    sigma_coincidence_times: Sequence[float] | None = None,
    basis_functions: int | None = None,
    max_condition: float = DEFAULT_MAX_CONDITION,
    warn_unstable: bool = True,
    input_limits: InputLimitsLike = None,
    anti_windup: str = "none",
) -> RPFCDesign:
    """Design an RPFC controller offline (eqs. 23-51).

    Parameters
    ----------
    model : DiscreteModel
        Square discrete plant.
    coincidence_points, time_constant
        The u0 (PFC) law, as in :func:`~rpfc.control.pfc.design_pfc`.
    switching_matrix : array_like, shape (m, n)
        S; ``S B`` must be invertible. See :mod:`rpfc.control.hypersurface`.
    sigma_coincidence_points : sequence of int
        Strictly increasing points for the sigma prediction.
    sigma_time_constant : float
        T_sigma in seconds (used by the "decay" and "printed" readings).
    sigma_reference : {"decay", "printed", "zero"}, optional
        Reading of the sigma target (docs/readings.md). "zero" is the paper preset.
    coincidence_times, sigma_coincidence_times : sequence of float, optional
        The two sets of points in seconds instead of samples (multiples of ``model.dt``).
    basis_functions, max_condition, warn_unstable, input_limits
        As in :func:`~rpfc.control.pfc.design_pfc`; the warning is about the
        augmented loop ``Ae + Be Fe`` (eqs. 50-53); the bounds act on u = u0 + u1.
    anti_windup : {"none", "applied", "conditional", "backcalc"}, optional
        How z is updated under saturation (:mod:`rpfc.control.constraints`); "none" is
        the paper.

    Returns
    -------
    RPFCDesign

    Raises
    ------
    DesignError
        Any invalid parameter; S of the wrong shape or ``S B`` singular; gamma
        ill-conditioned; unknown ``sigma_reference``; ``anti_windup="backcalc"`` with a
        sigma loop too fast for its tracking gain
        (:func:`~rpfc.control.constraints.check_backcalc`).

    Examples
    --------
    >>> from rpfc import DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_rpfc(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5, "zero")
    >>> d.Ksigma.shape
    (1, 1)
    """
    if sigma_reference not in SIGMA_REFERENCES:
        raise DesignError(
            "sigma_reference must be one of "
            f"{', '.join(map(repr, SIGMA_REFERENCES))}, got {sigma_reference!r}"
        )
    aw = check_anti_windup(anti_windup)
    limits = check_input_limits(input_limits, model.m)
    pfc = design_pfc(
        model,
        coincidence_points,
        time_constant,
        coincidence_times=coincidence_times,
        basis_functions=basis_functions,
        max_condition=max_condition,
        warn_unstable=False,
    )
    A, B, dt, n, m = model.A, model.B, model.dt, model.n, model.m
    if switching_matrix is None:
        raise DesignError("switching_matrix (S, m x n) is required")
    S = as_matrix(switching_matrix, "switching_matrix")
    if S.shape != (m, n):
        raise DesignError(f"switching_matrix must have shape (m, n) = ({m}, {n}), got {S.shape}")
    SB = S @ B
    sb_s = singular_values(SB, "S B")
    sb_cond = float(sb_s[0] / sb_s[-1]) if sb_s[-1] > 0 else float("inf")
    if not np.isfinite(sb_cond) or sb_cond > max_condition:
        raise DesignError(
            f"switching_matrix S gives a singular S B (condition number {sb_cond:.3g}); "
            "S must act on the states the input drives (S B invertible)"
        )
    spoints = check_coincidence_points(
        points_from_times(
            sigma_coincidence_points, sigma_coincidence_times, dt, "sigma_coincidence_points"
        ),
        "sigma_coincidence_points",
    )
    Ts = check_time_constant(sigma_time_constant, "sigma_time_constant")
    gamma = basis_matrix(S, A, B, spoints, dt, "sigma_coincidence_points")
    gamma_inv, gcond = invert_checked(
        gamma, "gamma", "sigma_coincidence_points", spoints, max_condition, dt
    )
    lam_s = response_lambda(spoints, dt, Ts)
    c = sigma_coefficients(sigma_reference, lam_s)
    srows = gamma_inv[:m, :]
    Ksigma = srows @ np.kron(c.reshape(-1, 1), np.eye(m))
    if aw == "backcalc":
        check_backcalc(Ksigma, SB)
    design = RPFCDesign(
        pfc=pfc,
        switching_matrix=S,
        sigma_coincidence_points=spoints,
        sigma_time_constant=Ts,
        sigma_reference=sigma_reference,
        lam_sigma=_frozen(lam_s),
        sigma_coefficients=_frozen(c),
        gamma=_frozen(gamma),
        gamma_inv=_frozen(gamma_inv),
        gamma_condition=gcond,
        sigma_input_rows=_frozen(srows),
        Ksigma=_frozen(Ksigma),
        SAmI=_frozen(S @ (A - np.eye(n))),
        SB=_frozen(SB),
        input_limits=limits,
        anti_windup=aw,
    )
    if warn_unstable:
        Ae, Be, Fe = augmented_matrices(A, B, S, pfc.Kx, Ksigma)  # (50)-(51)
        warn_unless_stable(Ae + Be @ Fe, "RPFC closed loop Ae + Be Fe")  # (53)
    return design


def rpfc_initial_state(design: RPFCDesign, x0: ArrayLike) -> RPFCState:
    """State after a reset at x0: ``z(0) = S x(0)`` (eq. 26).

    Parameters
    ----------
    design : RPFCDesign
        The law.
    x0 : array_like, shape (n,)
        The measured state at the reset, in the model's units.

    Returns
    -------
    RPFCState
        ``z = S x0``, and zero ``u0``, ``u1``, ``sigma``.

    Examples
    --------
    >>> from rpfc import DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_rpfc(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    >>> rpfc_initial_state(d, [1.0, 2.0]).z.tolist()
    [21.0]
    """
    x = check_vector(x0, design.model.n, "x0")
    zeros = np.zeros(design.model.m)
    return RPFCState(z=design.switching_matrix @ x, u0=zeros, u1=zeros, sigma=zeros)


def rpfc_step(
    design: RPFCDesign,
    state: RPFCState,
    x: ArrayLike,
    yc: ArrayLike,
    *,
    check: bool = True,
) -> tuple[FloatArray, RPFCState]:
    """One RPFC step, eqs. 23, 25, 37, 48-49 (pure function).

    Parameters
    ----------
    design : RPFCDesign
    state : RPFCState
        From :func:`rpfc_initial_state` or the previous step.
    x : array_like, shape (n,)
        Measured state x(k).
    yc : array_like, shape (m,)
        Command yc(k).
    check : bool, optional
        Validate shapes and finiteness (default).

    Returns
    -------
    u : ndarray, shape (m,)
        ``u0 + u1``; with ``design.input_limits`` constrained to them.
    state : RPFCState
        ``z(k+1)`` and this step's ``u0``, ``u1``, ``sigma`` (and, with input limits,
        the constrained ``u`` and the ``active`` channels).

    Examples
    --------
    On the nominal model sigma stays zero, so u1 = 0:

    >>> from rpfc import DiscreteModel
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_rpfc(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    >>> s = rpfc_initial_state(d, [0.0, 0.0])
    >>> u, s = rpfc_step(d, s, [0.0, 0.0], [1.0])
    >>> s.u1.tolist()
    [0.0]
    """
    if not isinstance(state, RPFCState):
        raise ControllerStateError(
            "rpfc_step needs an RPFCState; call rpfc_initial_state(design, x0) first"
        )
    if check:
        x = check_vector(x, design.model.n, "x")
        yc = check_vector(yc, design.model.m, "yc")
    else:
        x = np.asarray(x, dtype=np.float64)
    u0, _ = pfc_step(design.pfc, None, x, yc, check=False)  # (48) first block = PFC
    Sx = design.switching_matrix @ x
    z = state.z
    if design.anti_windup == "conditional" and state.active is not None:
        z = np.where(state.active, Sx - state.sigma, z)  # sigma held on active channels
    sigma = Sx - z  # (25)
    # (48)-(49): gamma nu = [r_sigma_j - sigma]_j = [c_j sigma]_j
    u1 = design.sigma_input_rows @ np.outer(design.sigma_coefficients, sigma).ravel()
    if design.input_limits is None:
        z_next = z + design.SAmI @ x + design.SB @ u0  # (37): u0 only
        return u0 + u1, RPFCState(z=z_next, u0=u0, u1=u1, sigma=sigma)
    u = u0 + u1
    uc, active = constrain(design.input_limits, u, state.u, design.model.dt)
    # "applied": u0 + (u_c - u) = u_c - u1, exactly u0 where no bound acts
    nominal = u0 + (uc - u) if design.anti_windup == "applied" else u0
    z_next = z + design.SAmI @ x + design.SB @ nominal  # (37), anti-windup
    if design.anti_windup == "backcalc":  # + g S B (u_c - u): back-calculation
        z_next = z_next + BACKCALC_GAIN * (design.SB @ (uc - u))
    return uc, RPFCState(z=z_next, u0=u0, u1=u1, sigma=sigma, u=uc, active=active)
