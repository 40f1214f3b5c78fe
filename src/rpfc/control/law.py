"""Uniform access to the loop laws, so a loop of the cascade can hold any of them.

PFC and RPFC designs dispatch to :func:`pfc_step` / :func:`rpfc_step`; any other design
object (the baselines in :mod:`rpfc.baselines`) provides the same two methods itself:
``initial_state(x0) -> state`` and ``step(state, x, yc) -> (u, state)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.control.pfc import PFCDesign, PFCState, check_vector, pfc_step
from rpfc.control.rpfc import RPFCDesign, rpfc_initial_state, rpfc_step
from rpfc.errors import DesignError

__all__ = ["LoopDesign", "LoopState", "initial_state", "law_step"]

LoopDesign = Any  # PFCDesign | RPFCDesign | a baseline design (see the module docstring)
LoopState = Any


def initial_state(design: LoopDesign, x0: ArrayLike) -> LoopState:
    """The state after a reset at ``x0`` for either design.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0)
    >>> initial_state(design_pfc(m, [2], 1.0), [0.0])
    PFCState()
    """
    if isinstance(design, RPFCDesign):
        return rpfc_initial_state(design, x0)
    if isinstance(design, PFCDesign):
        check_vector(x0, design.model.n, "x0")
        return PFCState()
    if hasattr(design, "initial_state") and hasattr(design, "step"):
        return design.initial_state(x0)
    raise DesignError(f"expected a loop design (PFC, RPFC or a baseline), got "
                      f"{type(design).__name__}")


def law_step(
    design: LoopDesign, state: LoopState, x: ArrayLike, yc: ArrayLike, *, check: bool = True
) -> tuple[NDArray[np.float64], LoopState]:
    """One step of either law: :func:`pfc_step` or :func:`rpfc_step`.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel([[1.0]], [[1.0]], [[1.0]], 1.0)
    >>> d = design_pfc(m, [1], 1.0)
    >>> law_step(d, initial_state(d, [0.0]), [0.0], [1.0])[0].round(4).tolist()
    [0.6321]
    """
    if isinstance(design, RPFCDesign):
        return rpfc_step(design, state, x, yc, check=check)
    if isinstance(design, PFCDesign):
        return pfc_step(design, state, x, yc, check=check)
    return design.step(state, x, yc)
