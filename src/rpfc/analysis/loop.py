"""The linear closed loop of a PFC or RPFC controller on a (possibly different) plant.

With the controller's model ``(A, B)`` in the law and the flown plant ``(Ap, Bp, C)``,
an input-matched disturbance ``d`` (added to the input the plant receives):

    u0     = Kx x + Kc yc                                    (22)
    sigma  = S x - z,   u1 = Ksigma sigma                    (25), (48)-(49)
    u      = u0 + u1                                         (23)
    x(k+1) = Ap x + Bp (u + d)                               (1)
    z(k+1) = z + S (A - I) x + S B u0                        (37)

so the loop on ``[x; z]`` (``x`` alone for PFC) is the linear system of
:func:`closed_loop_matrices`. On the design model it reduces to eqs. 50-53.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.control.controllers import PFC, RPFC
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.control.stability import check_plant as _check_plant
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = ["ClosedLoopMatrices", "closed_loop_matrices", "design_of", "to_statespace"]

FloatArray = NDArray[np.float64]


def design_of(controller: object) -> PFCDesign | RPFCDesign:
    """The design of a PFC/RPFC controller or design object, or raise DesignError."""
    design = controller.design if isinstance(controller, (PFC, RPFC)) else controller
    if not isinstance(design, (PFCDesign, RPFCDesign)):
        raise DesignError(
            f"controller must be a PFC, RPFC or their design, got {type(controller).__name__}"
        )
    return design


def check_plant(design: PFCDesign | RPFCDesign, plant: DiscreteModel | None) -> DiscreteModel:
    """The flown plant: the design model by default; a given one must match its shape
    (:func:`rpfc.control.stability.check_plant`)."""
    return _check_plant(design.model, plant)


@dataclass(frozen=True, eq=False)
class ClosedLoopMatrices:
    """``s(k+1) = F s + G [yc; d]``, ``[y; u] = H s + J [yc; d]`` of the loop.

    Attributes
    ----------
    F : ndarray, shape (ns, ns)
        ``ns = n`` (PFC) or ``n + m`` (RPFC, the state ``[x; z]``).
    G : ndarray, shape (ns, 2 m)
        Columns: command yc (m), input disturbance d (m).
    H : ndarray, shape (2 m, ns)
        Rows: output y (m), applied controller input u (m; without d).
    J : ndarray, shape (2 m, 2 m)
    dt : float
        Sampling time, s.
    m : int
        Number of inputs (= outputs) of the plant.
    state_names : tuple of str
    """

    F: FloatArray
    G: FloatArray
    H: FloatArray
    J: FloatArray
    dt: float
    m: int
    state_names: tuple[str, ...]


def closed_loop_matrices(
    controller: object, plant: DiscreteModel | None = None
) -> ClosedLoopMatrices:
    """The closed loop of a controller on ``plant`` (default: its design model).

    Parameters
    ----------
    controller : PFC, RPFC, PFCDesign or RPFCDesign
        The controller (or its design) whose gains close the loop.
    plant : DiscreteModel or None, optional
        The flown plant ``(Ap, Bp, C)``, of the design model's n, m and dt (a model
        mismatch); None: the design model.

    Returns
    -------
    ClosedLoopMatrices
        ``F, G, H, J`` of the loop on ``[x; z]`` (``x`` alone for PFC), inputs
        ``[yc; d]``, outputs ``[y; u]``, and the sampling time dt (s).

    Raises
    ------
    DesignError
        ``controller`` is not a PFC/RPFC (or design), or ``plant`` has another shape.

    Examples
    --------
    First-order plant ``x+ = 0.5 x + u``, one coincidence point: ``y(k+1) = y + lam (yc - y)``.

    >>> from rpfc import DiscreteModel, PFC
    >>> c = PFC(DiscreteModel([[0.5]], [[1.0]], [[1.0]], 1.0), [1], 1.0)
    >>> cl = closed_loop_matrices(c)
    >>> round(float(cl.F[0, 0]), 6), round(1 - float(c.design.lam[0]), 6)
    (0.367879, 0.367879)
    """
    design = design_of(controller)
    p = check_plant(design, plant)
    n, m = p.n, p.m
    Ap, Bp, C = p.A, p.B, p.C
    Kx, Kc = np.asarray(design.Kx), np.asarray(design.Kc)
    zm = np.zeros((m, m))
    if isinstance(design, RPFCDesign):
        S, Ks = design.switching_matrix, design.Ksigma
        Ku_x, Ku_z = Kx + Ks @ S, -Ks  # u = Ku_x x + Ku_z z + Kc yc
        F = np.block(
            [
                [Ap + Bp @ Ku_x, Bp @ Ku_z],
                [design.SAmI + design.SB @ Kx, np.eye(m)],  # (37)
            ]
        )
        G = np.block([[Bp @ Kc, Bp], [design.SB @ Kc, zm]])
        H = np.block([[C, np.zeros((m, m))], [Ku_x, Ku_z]])
        names = tuple(f"x{i}" for i in range(n)) + tuple(f"z{i}" for i in range(m))
    else:
        F = Ap + Bp @ Kx
        G = np.hstack([Bp @ Kc, Bp])
        H = np.vstack([C, Kx])
        names = tuple(f"x{i}" for i in range(n))
    J = np.block([[zm, zm], [Kc, zm]])
    return ClosedLoopMatrices(F=F, G=G, H=H, J=J, dt=p.dt, m=m, state_names=names)


def _control() -> Any:
    try:
        import control
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise DesignError("this needs python-control: pip install 'rpfc[control]'") from exc
    return control


def to_statespace(controller: object, plant: DiscreteModel | None = None) -> Any:
    """The closed loop as a labelled discrete ``control.StateSpace``.

    Inputs ``yc[i]`` (command) and ``disturbance[i]`` (input-matched, added to the
    plant input); outputs ``y[i]`` (plant output) and ``u[i]`` (controller input).

    Parameters
    ----------
    controller : PFC, RPFC, PFCDesign or RPFCDesign
        The controller (or its design) whose gains close the loop.
    plant : DiscreteModel or None, optional
        The flown plant, of the design model's n, m and dt; None: the design model.

    Returns
    -------
    control.StateSpace
        The discrete closed loop (:func:`closed_loop_matrices`), sampling time dt (s),
        with labelled inputs, outputs and states (``x[i]``, then ``z[i]`` for RPFC).

    Raises
    ------
    DesignError
        python-control is not installed, or as :func:`closed_loop_matrices`.

    Examples
    --------
    >>> from rpfc import DiscreteModel, PFC
    >>> sys = to_statespace(PFC(DiscreteModel([[0.5]], [[1.0]], [[1.0]], 1.0), [1], 1.0))
    >>> sys.input_labels, sys.output_labels, sys.dt
    (['yc[0]', 'disturbance[0]'], ['y[0]', 'u[0]'], 1.0)
    """
    control = _control()
    cl = closed_loop_matrices(controller, plant)
    m = cl.m
    return control.ss(
        cl.F,
        cl.G,
        cl.H,
        cl.J,
        cl.dt,
        inputs=[f"yc[{i}]" for i in range(m)] + [f"disturbance[{i}]" for i in range(m)],
        outputs=[f"y[{i}]" for i in range(m)] + [f"u[{i}]" for i in range(m)],
        states=list(cl.state_names),
        name="closed_loop",
    )
