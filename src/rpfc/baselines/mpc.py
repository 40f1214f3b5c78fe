"""Linear MPC on the same linear models, solved by OSQP (optional extra ``[baselines]``).

Sparse formulation over ``z = [x_0, ..., x_N, u_0, ..., u_{N-1}]``:

    minimise   sum_{k<N} (x_k - x_s)' Q (x_k - x_s) + (u_k - u_s)' R (u_k - u_s)
               + (x_N - x_s)' P (x_N - x_s)
    subject to x_0 = x(k),  x_{k+1} = A x_k + B u_k,  u_min <= u_k <= u_max

with the steady-state target ``(x_s, u_s)`` of the command (``(A - I) x_s + B u_s = 0``,
``C x_s = yc``) and the terminal weight P from the discrete Riccati equation, so that
without active constraints the first input is exactly the infinite-horizon LQ law
``u = u_s - K (x - x_s)``. Only q and the initial-state bounds change per step; OSQP is
warm-started from the previous solution.

Tuning (documented rule, so that the nominal tracking is comparable to PFC's):
``Q = C' C`` and ``R = rho I`` with rho chosen by bisection so that the slowest
closed-loop LQ pole has the same magnitude as the PFC design's spectral radius
(:func:`lq_weight_like`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from rpfc.budget import check_mpc
from rpfc.control.pfc import PFCDesign, check_vector
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = ["MPCDesign", "MPCState", "design_mpc", "lq_gain", "lq_weight_like"]

FloatArray = NDArray[np.float64]


def lq_gain(model: DiscreteModel, Q: FloatArray, R: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Infinite-horizon discrete LQ gain K (u = -K x) and Riccati solution P.

    Examples
    --------
    >>> m = DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0)
    >>> K, P = lq_gain(m, np.eye(1), np.eye(1))
    >>> round(float(K[0, 0]), 6)
    0.618034
    """
    try:
        P = scipy.linalg.solve_discrete_are(model.A, model.B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise DesignError(f"the LQ problem has no stabilising solution: {exc}") from exc
    K = np.linalg.solve(R + model.B.T @ P @ model.B, model.B.T @ P @ model.A)
    return K, P


def lq_weight_like(pfc: PFCDesign) -> float:
    """rho such that LQ with ``Q = C'C``, ``R = rho I`` has PFC's spectral radius.

    Parameters
    ----------
    pfc : PFCDesign
        The PFC design of the same loop.

    Returns
    -------
    float
        rho, dimensionless.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> rho = lq_weight_like(design_pfc(m, (80, 90, 150), 0.2))
    >>> 0 < rho < 1
    True
    """
    model = pfc.model
    target = float(np.max(np.abs(np.linalg.eigvals(model.A + model.B @ pfc.Kx))))
    Q = model.C.T @ model.C + 1e-9 * np.eye(model.n)

    def radius(log_rho: float) -> float:
        K, _ = lq_gain(model, Q, math.exp(log_rho) * np.eye(model.m))
        return float(np.max(np.abs(np.linalg.eigvals(model.A - model.B @ K))))

    lo, hi = math.log(1e-6), math.log(1e6)
    if not (radius(lo) <= target <= radius(hi)):
        raise DesignError("cannot match the PFC closed-loop speed with Q = C'C, R = rho I")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if radius(mid) < target:
            lo = mid
        else:
            hi = mid
    return math.exp(0.5 * (lo + hi))


@dataclass
class MPCState:
    """OSQP workspace (warm-started across steps) and the last solution status."""

    solver: Any
    status: str = ""
    iterations: int = 0


@dataclass(frozen=True, eq=False)
class MPCDesign:
    """An MPC controller: horizon, weights, bounds, and the QP matrices.

    Attributes
    ----------
    model : DiscreteModel
        The prediction model.
    horizon : int
        N, steps.
    Q, R, P : ndarray
        Stage state, input and terminal weights.
    K : ndarray
        The LQ gain the unconstrained MPC reproduces.
    u_min, u_max : ndarray
        Input bounds (``-inf``/``inf`` for none).
    target : ndarray
        Maps yc to ``[x_s; u_s]``.
    settings : dict
        OSQP settings.

    Examples
    --------
    Without active bounds the first input is the LQ law ``u = Kx x + Kc yc``; a bound
    clips it:

    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_mpc(m, horizon=10)
    >>> s = d.initial_state([0.0, 0.0])
    >>> u, s = d.step(s, [0.0, 0.0], [1.0])
    >>> s.status, bool(np.allclose(u, d.Kc @ [1.0], atol=1e-4))
    ('solved', True)
    >>> b = design_mpc(m, horizon=10, u_min=-0.5, u_max=0.5)
    >>> u, _ = b.step(b.initial_state([0.0, 0.0]), [0.0, 0.0], [1.0])
    >>> round(float(u[0]), 4)
    0.5
    """

    model: DiscreteModel
    horizon: int
    Q: FloatArray
    R: FloatArray
    P: FloatArray
    K: FloatArray
    u_min: FloatArray
    u_max: FloatArray
    target: FloatArray
    settings: dict[str, Any] = field(default_factory=dict)
    _P_qp: Any = None
    _A_qp: Any = None

    #: No sliding part (see :class:`~rpfc.control.law.LoopLaw`).
    records_sliding: ClassVar[bool] = False

    @property
    def Kx(self) -> FloatArray:
        """State gain of the unconstrained law (-K), for reports."""
        return -self.K

    @property
    def Kc(self) -> FloatArray:
        """Command gain of the unconstrained law."""
        n = self.model.n
        xs, us = self.target[:n], self.target[n:]
        return us + self.K @ xs

    def initial_state(self, x0: ArrayLike) -> MPCState:
        """A fresh OSQP workspace set up for this problem.

        Parameters
        ----------
        x0 : array_like, shape (n,)
            The measured state at the reset, in the model's units.

        Returns
        -------
        MPCState
            The state the first :meth:`step` takes.
        """
        try:
            import osqp
        except ImportError as exc:  # pragma: no cover - optional dependency
            raise DesignError("MPC needs OSQP: pip install 'rpfc[baselines]'") from exc
        x0v = check_vector(x0, self.model.n, "x0")
        q, lo, up = self._vectors(x0v, np.zeros(self.model.m))
        solver = osqp.OSQP()
        solver.setup(self._P_qp, q, self._A_qp, lo, up, **self.settings)
        return MPCState(solver=solver)

    def _vectors(self, x: FloatArray, yc: FloatArray) -> tuple[FloatArray, ...]:
        n, N = self.model.n, self.horizon
        ts = self.target @ yc
        xs, us = ts[:n], ts[n:]
        q = np.concatenate([np.tile(-self.Q @ xs, N), -self.P @ xs, np.tile(-self.R @ us, N)])
        leq = np.concatenate([-x, np.zeros(N * n)])
        lo = np.concatenate([leq, np.tile(self.u_min, N)])
        up = np.concatenate([leq, np.tile(self.u_max, N)])
        return q, lo, up

    def step(
        self, state: MPCState, x: ArrayLike, yc: ArrayLike, *, check: bool = True
    ) -> tuple[FloatArray, MPCState]:
        """Solve the QP for x(k), yc(k) (warm-started) and return u_0.

        The OSQP workspace in ``state`` is updated in place and returned.

        Parameters
        ----------
        state : MPCState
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
        state : MPCState
            The new state.
        """
        if check:
            x = check_vector(x, self.model.n, "x")
            yc = check_vector(yc, self.model.m, "yc")
        xv = np.asarray(x, dtype=float)
        q, lo, up = self._vectors(xv, np.asarray(yc, dtype=float))
        state.solver.update(q=q, l=lo, u=up)
        res = state.solver.solve(raise_error=False)
        state.status = str(res.info.status)
        state.iterations = int(res.info.iter)
        n, N, m = self.model.n, self.horizon, self.model.m
        if res.x is None or not np.all(np.isfinite(res.x[:1])):
            # solver failure: fall back to the LQ law, clipped to the bounds
            ts = self.target @ np.asarray(yc, dtype=float)
            u = np.clip(ts[n:] - self.K @ (xv - ts[:n]), self.u_min, self.u_max)
            return u, state
        start = n * (N + 1)
        return np.array(res.x[start : start + m]), state


def design_mpc(
    model: DiscreteModel,
    horizon: int = 20,
    Q: ArrayLike | None = None,
    R: ArrayLike | None = None,
    u_min: ArrayLike | float = -math.inf,
    u_max: ArrayLike | float = math.inf,
    *,
    like: PFCDesign | None = None,
    eps: float = 1e-6,
) -> MPCDesign:
    """Build an MPC design.

    Parameters
    ----------
    model : DiscreteModel
    horizon : int
        N, steps.
    Q, R : array_like, optional
        Weights; default ``Q = C'C`` and ``R = rho I`` tuned to ``like`` (a PFC design
        of the same loop) by :func:`lq_weight_like`, or ``R = I`` without ``like``.
    u_min, u_max : float or array_like
        Input bounds.
    like : PFCDesign, optional
        A PFC design of the same loop, to tune ``R`` to its speed.
    eps : float
        OSQP absolute and relative tolerances.

    Returns
    -------
    MPCDesign
        The controller (:meth:`MPCDesign.initial_state` sets up the OSQP workspace).

    Examples
    --------
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_mpc(m, horizon=10)
    >>> d.horizon, d.K.shape
    (10, (1, 2))
    """
    if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
        raise DesignError(f"horizon must be a positive integer, got {horizon!r}")
    n, m = model.n, model.m
    check_mpc(horizon, n, m)
    Qm = (model.C.T @ model.C + 1e-9 * np.eye(n)) if Q is None else np.asarray(Q, float)
    if R is None:
        Rm = (lq_weight_like(like) if like is not None else 1.0) * np.eye(m)
    else:
        Rm = np.atleast_2d(np.asarray(R, float))
        if Rm.shape == (1, 1) and m > 1:
            Rm = float(Rm[0, 0]) * np.eye(m)
    if Qm.shape != (n, n) or Rm.shape != (m, m):
        raise DesignError(f"Q must be ({n}, {n}) and R ({m}, {m})")
    K, P = lq_gain(model, Qm, Rm)
    lo = np.broadcast_to(np.asarray(u_min, float), (m,)).copy()
    hi = np.broadcast_to(np.asarray(u_max, float), (m,)).copy()
    if np.any(lo >= hi):
        raise DesignError("u_min must be below u_max")
    M = np.block([[model.A - np.eye(n), model.B], [model.C, np.zeros((m, m))]])
    rhs = np.vstack([np.zeros((n, m)), np.eye(m)])
    target, *_ = np.linalg.lstsq(M, rhs, rcond=None)
    N = int(horizon)
    P_qp = sp.block_diag([sp.kron(sp.eye(N), Qm), P, sp.kron(sp.eye(N), Rm)], format="csc")
    Ax = sp.kron(sp.eye(N + 1), -sp.eye(n)) + sp.kron(sp.eye(N + 1, k=-1), model.A)
    Bu = sp.kron(sp.vstack([sp.csc_matrix((1, N)), sp.eye(N)]), model.B)
    Aeq = sp.hstack([Ax, Bu])
    Aineq = sp.hstack([sp.csc_matrix((N * m, (N + 1) * n)), sp.eye(N * m)])
    A_qp = sp.vstack([Aeq, Aineq], format="csc")
    settings = {
        "verbose": False,
        "warm_starting": True,
        "eps_abs": eps,
        "eps_rel": eps,
        "polishing": False,
        "max_iter": 4000,
    }
    return MPCDesign(
        model=model,
        horizon=N,
        Q=Qm,
        R=Rm,
        P=P,
        K=K,
        u_min=lo,
        u_max=hi,
        target=np.asarray(target),
        settings=settings,
        _P_qp=sp.triu(P_qp, format="csc"),
        _A_qp=A_qp,
    )
