"""The loop-law protocol: what a loop of the cascade needs from its controller.

A loop holds a frozen design object that knows its prediction model, the gains of its
linear part, how to reset and how to step. :class:`~rpfc.PFCDesign`,
:class:`~rpfc.RPFCDesign` and the baselines of :mod:`rpfc.baselines` (MPC, PID, ISMC)
all implement :class:`LoopLaw`; the step is a pure function of the design, the state, the
measured state x(k) and the command yc(k), and returns the new state.

:func:`initial_state` and :func:`law_step` are the same two calls as plain functions.
"""

from __future__ import annotations

from typing import Any, Protocol, TypeVar, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = ["LoopDesign", "LoopLaw", "LoopState", "SlidingState", "initial_state", "law_step"]

FloatArray = NDArray[np.float64]

StateT = TypeVar("StateT")


@runtime_checkable
class LoopLaw(Protocol[StateT]):
    """A discrete control law ``u(k) = law(state, x(k), yc(k))`` of one cascade loop.

    Attributes
    ----------
    model : DiscreteModel
        The prediction model of the loop (n states, m inputs = m outputs, dt in s).
    Kx : ndarray, shape (m, n)
        State gain of the law's linear part ``u = Kx x + Kc yc`` (for reports; for
        RPFC and ISMC the gain of u0).
    Kc : ndarray, shape (m, m)
        Command gain of the same linear part.
    records_sliding : bool
        True when the law has an integral sliding part: then every state it returns is
        a :class:`SlidingState` (``u0``, ``u1``, ``sigma`` of the last step), which a
        flight records per loop.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> d = design_pfc(DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0), [1], 1.0)
    >>> isinstance(d, LoopLaw), d.records_sliding
    (True, False)
    >>> u, state = d.step(d.initial_state([0.0]), [0.0], [1.0])
    >>> u.round(4).tolist()
    [0.6321]
    """

    @property
    def model(self) -> DiscreteModel:
        """The prediction model."""
        ...

    @property
    def Kx(self) -> FloatArray:
        """State gain of the linear part, shape (m, n)."""
        ...

    @property
    def Kc(self) -> FloatArray:
        """Command gain of the linear part, shape (m, m)."""
        ...

    @property
    def records_sliding(self) -> bool:
        """Whether the states carry ``u0``, ``u1`` and ``sigma`` (a sliding part)."""
        ...

    def initial_state(self, x0: ArrayLike) -> StateT:
        """The state after a reset at the measured state ``x0``.

        Parameters
        ----------
        x0 : array_like, shape (n,)
            The measured state, in the model's units.

        Returns
        -------
        state
            The law's own state type.
        """
        ...

    def step(
        self, state: StateT, x: ArrayLike, yc: ArrayLike, *, check: bool = True
    ) -> tuple[FloatArray, StateT]:
        """One step: the input u(k), shape (m,), and the new state (pure).

        Parameters
        ----------
        state : state
            What the last step (or :meth:`initial_state`) returned.
        x : array_like, shape (n,)
            The measured state x(k).
        yc : array_like, shape (m,)
            The command yc(k).
        check : bool, optional
            False skips validating the shapes and finiteness of ``x`` and ``yc`` (hot
            loops that already validated them).

        Returns
        -------
        u : ndarray, shape (m,)
            The input u(k).
        state : state
            The new state.
        """
        ...


@runtime_checkable
class SlidingState(Protocol):
    """The state of a law with a sliding part (RPFC, ISMC): values of its last step.

    Attributes
    ----------
    u0 : ndarray, shape (m,)
        Nominal (PFC) input (eq. 23).
    u1 : ndarray, shape (m,)
        Sliding input (eq. 23).
    sigma : ndarray, shape (m,)
        Switching function ``S x - z`` (eq. 25).
    """

    @property
    def u0(self) -> FloatArray: ...

    @property
    def u1(self) -> FloatArray: ...

    @property
    def sigma(self) -> FloatArray: ...


@runtime_checkable
class LoopState(Protocol):
    """The state a loop law carries from one sample to the next: what its
    ``initial_state`` returns and its ``step`` takes back. Opaque to the cascade, which
    only hands it back to the law (and records ``u0``, ``u1``, ``sigma`` of a
    :class:`SlidingState`): :class:`~rpfc.PFCState`, :class:`~rpfc.RPFCState`, the
    baselines' states, or a user law's own.

    Examples
    --------
    >>> from rpfc import PFCState
    >>> isinstance(PFCState(), LoopState)
    True
    """


#: A loop law of any state type (the name other modules use for a loop's design). Its
#: state type is the law's own, so the parameter is ``Any`` here: a law taking a
#: ``PFCState`` is not a law taking every :class:`LoopState` (its ``step`` is invariant
#: in the state), and :func:`initial_state` / :func:`law_step` keep the law's own type.
LoopDesign = LoopLaw[Any]


def initial_state(design: LoopLaw[StateT], x0: ArrayLike) -> StateT:
    """The state after a reset at ``x0``: ``design.initial_state(x0)``.

    Raises
    ------
    DesignError
        ``design`` is not a loop law.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0)
    >>> initial_state(design_pfc(m, [2], 1.0), [0.0])
    PFCState()
    """
    if not isinstance(design, LoopLaw):
        raise DesignError(
            f"expected a loop design (PFC, RPFC or a baseline), got {type(design).__name__}"
        )
    return design.initial_state(x0)


def law_step(
    design: LoopLaw[StateT], state: StateT, x: ArrayLike, yc: ArrayLike, *, check: bool = True
) -> tuple[FloatArray, StateT]:
    """One step of any loop law: ``design.step(state, x, yc, check=check)``.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0)
    >>> d = design_pfc(m, [1], 1.0)
    >>> law_step(d, initial_state(d, [0.0]), [0.0], [1.0])[0].round(4).tolist()
    [0.6321]
    """
    return design.step(state, x, yc, check=check)
