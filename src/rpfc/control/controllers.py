"""The stateful controllers: :class:`PFC` and :class:`RPFC`.

Each is a thin wrapper that keeps the state between samples and calls the one pure law
(:func:`~rpfc.control.pfc.pfc_step`, :func:`~rpfc.control.rpfc.rpfc_step`) on its frozen
design (:func:`~rpfc.control.pfc.design_pfc`, :func:`~rpfc.control.rpfc.design_rpfc`).
Call ``reset(x0)`` before the first ``step``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Generic, Self, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.control.pfc import PFCDesign, PFCState, check_vector, design_pfc, pfc_step
from rpfc.control.rpfc import RPFCDesign, RPFCState, design_rpfc, rpfc_initial_state, rpfc_step
from rpfc.errors import ControllerStateError, DesignError
from rpfc.linear import DiscreteModel

__all__ = ["PFC", "RPFC"]

FloatArray = NDArray[np.float64]


def _check_options(design: Callable[..., object], options: dict[str, object], who: str) -> None:
    """Refuse a keyword that ``design`` does not take, naming it and the nearest one it
    does (a misspelt option would otherwise be a bare ``TypeError``).

    Examples
    --------
    >>> _check_options(design_pfc, {"time_constnat": 3}, "PFC")
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: PFC() has no option 'time_constnat'; did you mean 'time_constant'?
    """
    import difflib
    import inspect

    known = [n for n in inspect.signature(design).parameters if n != "model"]
    for name in options:
        if name not in known:
            near = difflib.get_close_matches(name, known, n=1)
            hint = f"did you mean {near[0]!r}?" if near else "its options: " + ", ".join(known)
            raise DesignError(f"{who}() has no option {name!r}; {hint}")


DesignT = TypeVar("DesignT", PFCDesign, RPFCDesign)
StateT = TypeVar("StateT", PFCState, RPFCState)


class _Controller(Generic[DesignT, StateT]):
    """What PFC and RPFC share: the frozen design, its gains, and the state kept between
    samples, which exists only after ``reset`` (both raise before it, alike)."""

    design: DesignT
    _state: StateT | None

    @classmethod
    def from_design(cls, design: DesignT) -> Self:
        """Wrap an existing design without redesigning."""
        obj = cls.__new__(cls)
        obj.design = design
        obj._state = None
        return obj

    @property
    def model(self) -> DiscreteModel:
        """The prediction model."""
        return self.design.model

    @property
    def Kx(self) -> FloatArray:
        """State gain of ``u0 = Kx x + Kc yc`` (all of u for PFC)."""
        return self.design.Kx

    @property
    def Kc(self) -> FloatArray:
        """Command gain of ``u0 = Kx x + Kc yc`` (all of u for PFC)."""
        return self.design.Kc

    def _need_state(self) -> StateT:
        if self._state is None:
            name = type(self).__name__
            raise ControllerStateError(f"{name}.step called before reset(x0); call reset(x0) first")
        return self._state

    @property
    def active(self) -> NDArray[np.bool_] | None:
        """Channels the input limits clipped at the last step (None without limits)."""
        return self._need_state().active


class PFC(_Controller[PFCDesign, PFCState]):
    """Predictive Functional Control (thin stateful wrapper around :func:`pfc_step`).

    Call :meth:`reset` before the first :meth:`step` (like :class:`~rpfc.RPFC`).

    Parameters
    ----------
    model : DiscreteModel
        Square discrete plant: ``x(k+1) = A x + B u``, ``y = C x``, sampled every
        ``model.dt`` seconds; x, u and y in the plant's own units.
    coincidence_points : sequence of int
        N strictly increasing offsets, in samples (N basis functions); the paper uses 3.
    time_constant : float
        Reference-trajectory time constant T, s (eq. 18).
    coincidence_times : sequence of float, optional
        The coincidence points in seconds instead (keyword; multiples of ``model.dt``).
    **options
        Passed to :func:`design_pfc`: ``basis_functions`` (count check),
        ``max_condition`` (largest cond(beta), dimensionless), ``warn_unstable`` (bool),
        ``input_limits`` (bounds of u).

    Attributes
    ----------
    design : PFCDesign
    Kx, Kc : ndarray
        Gains of the equivalent law ``u = Kx x + Kc yc``.

    Examples
    --------
    >>> from rpfc import DiscreteModel, PFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> c = PFC(m, (80, 90, 150), 0.2)
    >>> c.reset([0.0, 0.0])
    >>> u = c.step([0.0, 0.0], [1.0])
    >>> u.shape
    (1,)
    """

    def __init__(
        self,
        model: DiscreteModel,
        coincidence_points: Sequence[int] | None = None,
        time_constant: float | None = None,
        *,
        coincidence_times: Sequence[float] | None = None,
        **options: object,
    ) -> None:
        _check_options(design_pfc, options, "PFC")
        self.design = design_pfc(
            model,
            coincidence_points,
            time_constant,
            coincidence_times=coincidence_times,
            **options,  # type: ignore[arg-type]
        )
        self._state: PFCState | None = None

    def reset(self, x0: ArrayLike | None = None) -> None:
        """Reset the controller (PFC is memoryless; ``x0`` is only validated).

        Parameters
        ----------
        x0 : array_like, shape (n,), optional
            The measured state at the reset, in the plant's units.
        """
        if x0 is not None:
            check_vector(x0, self.design.model.n, "x0")
        self._state = PFCState()

    def step(self, x: ArrayLike, yc: ArrayLike) -> FloatArray:
        """Compute u(k) (input units) from the measured state x(k) and the command yc(k).

        Parameters
        ----------
        x : array_like, shape (n,)
            The measured state x(k), in the plant's units.
        yc : array_like, shape (m,)
            The command yc(k), in the output's units.

        Returns
        -------
        ndarray, shape (m,)
            The input u(k), in the plant's input units.

        Raises
        ------
        ControllerStateError
            Before :meth:`reset`.
        """
        u, self._state = pfc_step(self.design, self._need_state(), x, yc)
        return u

    def __repr__(self) -> str:
        d = self.design
        return (
            f"PFC(n={d.model.n}, m={d.model.m}, coincidence_points={d.coincidence_points}, "
            f"time_constant={d.time_constant})"
        )


class RPFC(_Controller[RPFCDesign, RPFCState]):
    """Robust PFC (thin stateful wrapper around :func:`rpfc_step`).

    Call :meth:`reset` before the first :meth:`step` (like :class:`~rpfc.PFC`).

    Parameters
    ----------
    model : DiscreteModel
        Square discrete plant: ``x(k+1) = A x + B u``, ``y = C x``, sampled every
        ``model.dt`` seconds; x, u and y in the plant's own units.
    coincidence_points : sequence of int
        Coincidence points of the nominal law u0, in samples (their number = the
        number of basis functions; the paper uses 3).
    time_constant : float
        T of u0's reference trajectory, s (eq. 18).
    switching_matrix : array_like, shape (m, n)
        S of ``sigma = S x - z`` (eq. 25), in input-per-state units chosen so that
        ``S B`` is invertible; see :mod:`rpfc.control.hypersurface`.
    sigma_coincidence_points : sequence of int
        Coincidence points of the sigma law u1, in samples.
    sigma_time_constant : float
        T_sigma of sigma's reference, s (eq. 45).
    sigma_reference : {"decay", "printed", "zero"}, optional
        Reading of sigma's target (docs/readings.md).
    coincidence_times, sigma_coincidence_times : sequence of float, optional
        The points in seconds instead (keywords; multiples of ``model.dt``).
    **options
        Passed to :func:`design_rpfc`: ``basis_functions``, ``max_condition``
        (dimensionless), ``warn_unstable``, ``input_limits`` (bounds of u) and
        ``anti_windup`` (``"none"``, ``"applied"``, ``"conditional"``, ``"backcalc"``;
        :mod:`rpfc.control.constraints`).

    Attributes
    ----------
    design : RPFCDesign
    u0, u1, sigma : ndarray
        Values of the last step.
    z : ndarray
        The auxiliary variable carried to the next step (S x0 after ``reset``).

    Examples
    --------
    >>> from rpfc import DiscreteModel, RPFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> c = RPFC(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5, "zero")
    >>> c.reset([0.0, 0.0])
    >>> u = c.step([0.0, 0.0], [1.0])
    >>> bool(np.allclose(u, c.u0 + c.u1))
    True
    """

    def __init__(
        self,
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
        **options: object,
    ) -> None:
        _check_options(design_rpfc, options, "RPFC")
        self.design = design_rpfc(
            model,
            coincidence_points,
            time_constant,
            switching_matrix,
            sigma_coincidence_points,
            sigma_time_constant,
            sigma_reference,
            coincidence_times=coincidence_times,
            sigma_coincidence_times=sigma_coincidence_times,
            **options,  # type: ignore[arg-type]
        )
        self._state: RPFCState | None = None

    @property
    def state(self) -> RPFCState:
        """The current :class:`RPFCState` (raises before ``reset``)."""
        return self._need_state()

    @property
    def z(self) -> FloatArray:
        """Auxiliary variable carried to the next step."""
        return self._need_state().z

    @property
    def u0(self) -> FloatArray:
        """Nominal (PFC) part of the last input."""
        return self._need_state().u0

    @property
    def u1(self) -> FloatArray:
        """Sliding part of the last input."""
        return self._need_state().u1

    @property
    def sigma(self) -> FloatArray:
        """Switching function at the last step."""
        return self._need_state().sigma

    def reset(self, x0: ArrayLike) -> None:
        """Start at state x0: ``z = S x0``.

        Parameters
        ----------
        x0 : array_like, shape (n,)
            The measured state at the reset, in the plant's units.
        """
        self._state = rpfc_initial_state(self.design, x0)

    def step(self, x: ArrayLike, yc: ArrayLike) -> FloatArray:
        """Compute u(k) = u0 + u1 from x(k) and yc(k); updates z.

        Parameters
        ----------
        x : array_like, shape (n,)
            The measured state x(k), in the plant's units.
        yc : array_like, shape (m,)
            The command yc(k), in the output's units.

        Returns
        -------
        ndarray, shape (m,)
            The input u(k), in the plant's input units.

        Raises
        ------
        ControllerStateError
            Before :meth:`reset`.
        """
        u, self._state = rpfc_step(self.design, self._need_state(), x, yc)
        return u

    def __repr__(self) -> str:
        d = self.design
        return (
            f"RPFC(n={d.model.n}, m={d.model.m}, coincidence_points={d.pfc.coincidence_points}, "
            f"sigma_coincidence_points={d.sigma_coincidence_points}, "
            f"sigma_reference={d.sigma_reference!r})"
        )
