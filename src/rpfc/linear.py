"""Discrete-time linear plant models (paper eqs. 1-2).

``x(k+1) = A x(k) + B u(k)``, ``y(k) = C x(k)``, sampled every ``dt`` seconds.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.errors import DesignError
from rpfc.fields import plain_number

__all__ = ["DiscreteModel", "as_matrix"]

FloatArray = NDArray[np.float64]


def as_matrix(value: ArrayLike, name: str, *, ndim: int = 2) -> FloatArray:
    """Convert ``value`` to a finite float array of ``ndim`` dimensions, or raise.

    Parameters
    ----------
    value : array_like
        The matrix (or vector for ``ndim=1``).
    name : str
        Parameter name used in the error message.
    ndim : int, optional
        Required number of dimensions (1 or 2). Scalars and vectors are promoted
        to 2-D when ``ndim=2``.

    Returns
    -------
    numpy.ndarray
        A new, read-only float64 array.

    Raises
    ------
    DesignError
        If the value is not numeric, has too many dimensions or non-finite entries.

    Examples
    --------
    >>> as_matrix([[1, 2], [3, 4]], "A").shape
    (2, 2)
    >>> as_matrix(5.0, "B").shape
    (1, 1)
    """
    if value is None or isinstance(value, (str, bytes)):  # np.array would make NaN or text
        raise DesignError(f"{name} must be a numeric array, got {value!r}")
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{name} must be a numeric array, got {value!r}") from exc
    if ndim == 2:
        if arr.ndim == 0:
            arr = arr.reshape(1, 1)
        elif arr.ndim == 1:
            arr = arr.reshape(-1, 1) if name in {"B"} else arr.reshape(1, -1)
    if arr.ndim != ndim:
        raise DesignError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    if arr.size == 0:
        raise DesignError(f"{name} must not be empty, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DesignError(f"{name} has non-finite entries (NaN or inf); every entry must be finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class DiscreteModel:
    """A validated, immutable discrete-time state-space model (paper eqs. 1-2).

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n, m)
        Input matrix.
    C : array_like, shape (m, n)
        Output matrix. PFC needs a square plant: as many outputs as inputs.
    dt : float
        Sampling time in seconds, > 0.

    Raises
    ------
    DesignError
        If the dimensions are inconsistent, the plant is not square, an entry is
        not finite, or ``dt <= 0``.

    Examples
    --------
    >>> m = DiscreteModel([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [[1.0, 0.0]], 0.1)
    >>> m.n, m.m
    (2, 1)
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    dt: float

    def __post_init__(self) -> None:
        A = as_matrix(self.A, "A")
        B = as_matrix(self.B, "B")
        C = as_matrix(self.C, "C")
        dt = plain_number(self.dt)
        if dt is None or not np.isfinite(dt) or dt <= 0.0:
            raise DesignError(f"dt must be a positive number of seconds, got {self.dt!r}")
        n = A.shape[0]
        if A.shape != (n, n):
            raise DesignError(f"A must be square (n x n), got shape {A.shape}")
        if B.shape[0] != n:
            raise DesignError(f"B must have n = {n} rows to match A, got shape {B.shape}")
        if C.shape[1] != n:
            raise DesignError(f"C must have n = {n} columns to match A, got shape {C.shape}")
        if C.shape[0] != B.shape[1]:
            raise DesignError(
                "the plant must be square (as many outputs as inputs): "
                f"B has {B.shape[1]} input(s) but C has {C.shape[0]} output(s)"
            )
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "dt", dt)

    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def m(self) -> int:
        """Number of inputs (= number of outputs)."""
        return int(self.B.shape[1])

    @classmethod
    def from_continuous(cls, A: ArrayLike, B: ArrayLike, C: ArrayLike, dt: float) -> DiscreteModel:
        """Discretise ``x' = A x + B u, y = C x`` by zero-order hold.

        ``Ad = expm(A dt)``, ``Bd = int_0^dt expm(A s) ds B``: the upper rows of
        ``expm(dt [[A, B], [0, 0]])``, computed as :func:`scipy.signal.cont2discrete`
        (``method="zoh"``) computes them, bit for bit, with :func:`scipy.linalg.expm`
        alone (``scipy.signal`` takes about a second of CPU to import: every campaign
        worker paid it for this).

        Parameters
        ----------
        A, B, C : array_like
            Continuous-time matrices.
        dt : float
            Sampling time in seconds, > 0.

        Returns
        -------
        DiscreteModel

        Examples
        --------
        >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.1)
        >>> m.A.round(3).tolist(), m.B.round(4).ravel().tolist()
        ([[1.0, 0.1], [0.0, 1.0]], [0.005, 0.1])
        """
        if not _positive(dt):
            raise DesignError(f"dt must be a positive number of seconds, got {dt!r}")
        Ac, Bc, Cc = as_matrix(A, "A"), as_matrix(B, "B"), as_matrix(C, "C")
        cls(Ac, Bc, Cc, float(dt))  # validates the dimensions before scipy sees them
        import scipy.linalg  # here, not at import: the declarations load no scipy

        n, m = Ac.shape[0], Bc.shape[1]
        em = np.vstack((np.hstack((Ac, Bc)), np.hstack((np.zeros((m, n)), np.zeros((m, m))))))
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # overflow: refused below
            ms = scipy.linalg.expm(float(dt) * em)[:n, :]
        Ad, Bd, Cd = ms[:, :n], ms[:, n:], Cc
        if not (np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd))):
            raise DesignError(
                f"the zero-order hold of A, B at dt = {dt} s overflows (exp(A dt) is not "
                "finite in double precision); scale A, B or shorten dt"
            )
        return cls(Ad, Bd, Cd, float(dt))

    @classmethod
    def from_statespace(cls, sys: Any, dt: float | None = None) -> DiscreteModel:
        """Build a model from a python-control ``StateSpace`` or ``TransferFunction``.

        A transfer function is first converted to a state-space realisation by
        ``control.ss`` (its states are then those of that realisation, not physical
        ones). A continuous system (``sys.dt == 0``) is discretised by zero-order hold
        at ``dt``; a discrete one uses its own sampling time (``dt`` must then be
        omitted or equal). The feed-through ``D`` must be zero (PFC assumes
        ``y = C x``: a strictly proper transfer function).

        Parameters
        ----------
        sys : control.StateSpace or control.TransferFunction
            The system. python-control is imported only here (optional extra).
        dt : float, optional
            Sampling time for a continuous system, s.

        Returns
        -------
        DiscreteModel

        Examples
        --------
        >>> import control
        >>> sys = control.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0)
        >>> DiscreteModel.from_statespace(sys, dt=0.1).dt
        0.1
        >>> DiscreteModel.from_statespace(control.tf([1.0], [1.0, 2.0, 1.0]), dt=0.1).n
        2
        """
        try:
            import control
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise DesignError(
                "from_statespace needs python-control: pip install 'rpfc[control]'"
            ) from exc
        if isinstance(sys, control.TransferFunction):
            try:
                sys = control.ss(sys)
            except (ValueError, TypeError, ImportError, control.ControlMIMONotImplemented) as exc:
                raise DesignError(
                    f"the transfer function could not be converted to a state space: {exc}"
                ) from exc
        for attr in ("A", "B", "C", "D"):
            if not hasattr(sys, attr):
                raise DesignError(
                    "sys must be a control.StateSpace or TransferFunction, "
                    f"got {type(sys).__name__}"
                )
        D = np.asarray(sys.D, dtype=float)
        if D.size and np.any(D != 0.0):
            raise DesignError("sys.D must be zero: PFC assumes y = C x (no feed-through)")
        sys_dt = sys.dt
        if sys_dt is None or sys_dt is True:
            raise DesignError(
                "sys.dt is unspecified; give a continuous (dt=0) or discrete (dt>0) system"
            )
        if sys_dt == 0:
            if dt is None:
                raise DesignError("dt is required to discretise a continuous StateSpace")
            return cls.from_continuous(sys.A, sys.B, sys.C, dt)
        if dt is not None and not np.isclose(float(dt), float(sys_dt)):
            raise DesignError(
                f"dt={dt} differs from the discrete system's own sampling time {sys_dt}; omit dt"
            )
        return cls(sys.A, sys.B, sys.C, float(sys_dt))

    def simulate(self, u: ArrayLike, x0: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Simulate the model in open loop over an input sequence (no controller).

        For the closed loop with a PFC/RPFC controller use
        :func:`rpfc.analysis.simulate_linear` (docs/guide/own-plant.md).

        Parameters
        ----------
        u : array_like, shape (steps, m)
            Inputs.
        x0 : array_like, shape (n,)
            Initial state.

        Returns
        -------
        x : ndarray, shape (steps + 1, n)
        y : ndarray, shape (steps + 1, m)

        Examples
        --------
        >>> m = DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0)
        >>> m.simulate([[1.0], [1.0]], [0.0])[1].ravel().tolist()
        [0.0, 1.0, 2.0]
        """
        U = np.atleast_2d(np.asarray(u, dtype=float))
        if U.shape[1] != self.m:
            raise DesignError(f"u must have shape (steps, {self.m}), got {U.shape}")
        x = np.asarray(x0, dtype=float).reshape(-1)
        if x.shape != (self.n,):
            raise DesignError(f"x0 must have shape ({self.n},), got {x.shape}")
        X = np.empty((U.shape[0] + 1, self.n))
        X[0] = x
        for k in range(U.shape[0]):
            X[k + 1] = self.A @ X[k] + self.B @ U[k]
        return X, X @ self.C.T

    def __repr__(self) -> str:
        return f"DiscreteModel(n={self.n}, m={self.m}, dt={self.dt})"


def _positive(dt: object) -> bool:
    v = plain_number(dt)
    return v is not None and bool(np.isfinite(v) and v > 0.0)
