"""The loop of a PFC/RPFC controller broken at the plant input: :func:`loop_transfer`.

With the plant input ``v`` cut from the controller's output ``u`` (``yc = 0``), the
open loop on ``s = [x; z]`` (``x`` for PFC) is

    s(k+1) = Ao s + Bo v,   u = Ko s,      Ao = [Ap, 0; S (A - I) + S B Kx, I],  Bo = [Bp; 0]
                                           Ko = [Kx + Ksigma S, -Ksigma]

and ``L(z) = -Ko (z I - Ao)^-1 Bo`` in python-control's negative-feedback convention;
closing ``v = u`` gives back the closed loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.analysis.loop import check_plant, design_of
from rpfc.control.rpfc import RPFCDesign
from rpfc.linear import DiscreteModel

__all__ = ["LoopTransfer", "loop_transfer"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
#: Frequencies in rad/s (anything :func:`numpy.asarray` takes).
ArrayLikeFloat = Any


@dataclass(frozen=True, eq=False)
class LoopTransfer:
    """``L(z) = C (z I - A)^-1 B`` of the loop broken at the plant input (D = 0).

    Attributes
    ----------
    A, B, C : ndarray
        A state-space realisation; ``C`` carries the minus sign of negative feedback.
    dt : float
        Sampling time, s.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    dt: float

    @property
    def m(self) -> int:
        """Number of loop channels (plant inputs)."""
        return int(self.B.shape[1])

    def response(self, omega: ArrayLikeFloat) -> ComplexArray:
        """``L(e^{j omega dt})`` at each frequency.

        Parameters
        ----------
        omega : array_like
            Frequencies, rad/s (a scalar or a 1-D array).

        Returns
        -------
        ndarray of complex, shape (len(omega), m, m)
            The loop's frequency response; ``inf`` at a frequency exactly on a pole.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=np.float64))
        z = np.exp(1j * w * self.dt)
        n = self.A.shape[0]
        M = z[:, None, None] * np.eye(n)[None] - self.A[None]
        try:
            X = np.linalg.solve(M, np.broadcast_to(self.B, (w.size, *self.B.shape)))
        except np.linalg.LinAlgError:  # a frequency exactly on a pole: inf there
            X = np.empty((w.size, *self.B.shape), dtype=np.complex128)
            for k in range(w.size):
                try:
                    X[k] = np.linalg.solve(M[k], self.B)
                except np.linalg.LinAlgError:
                    X[k] = np.inf
        return np.einsum("ij,wjk->wik", self.C, X)

    def channel(self, i: int) -> LoopTransfer:
        """The SISO loop of channel ``i`` with every other channel closed.

        Parameters
        ----------
        i : int
            The channel (plant input), 0-based.

        Returns
        -------
        LoopTransfer
            A one-input, one-output loop broken at input ``i``.
        """
        others = [j for j in range(self.m) if j != i]
        # closing v_j = u_j = -(C s)_j for j != i
        A = self.A - self.B[:, others] @ self.C[others, :]
        return LoopTransfer(A, self.B[:, [i]], self.C[[i], :], self.dt)

    def to_statespace(self) -> Any:
        """As a discrete ``control.StateSpace`` (needs python-control).

        Returns
        -------
        control.StateSpace
            ``(A, B, C, 0)`` with sampling time ``dt``.
        """
        import control

        return control.ss(self.A, self.B, self.C, np.zeros((self.m, self.m)), self.dt)


def loop_transfer(controller: object, plant: DiscreteModel | None = None) -> LoopTransfer:
    """The loop transfer ``L`` of a controller on ``plant``, broken at the plant input.

    Parameters
    ----------
    controller : PFC, RPFC, PFCDesign or RPFCDesign
        The controller (or its design).
    plant : DiscreteModel, optional
        The true plant; by default the design model.

    Returns
    -------
    LoopTransfer
        A realisation of ``L(z)``; an RPFC loop carries its sigma integrators as states.

    Examples
    --------
    >>> from rpfc import DiscreteModel, PFC
    >>> c = PFC(DiscreteModel([[0.5]], [[1.0]], [[1.0]], 1.0), [1], 1.0)
    >>> L = loop_transfer(c)
    >>> bool(np.isclose(L.response([0.0])[0, 0, 0], -c.Kx[0, 0] / (1 - 0.5)))
    True
    """
    design = design_of(controller)
    p = check_plant(design, plant)
    n, m = p.n, p.m
    Kx = np.asarray(design.Kx)
    if isinstance(design, RPFCDesign):
        S, Ks = design.switching_matrix, design.Ksigma
        A = np.block([[p.A, np.zeros((n, m))], [design.SAmI + design.SB @ Kx, np.eye(m)]])
        B = np.vstack([p.B, np.zeros((m, m))])
        K = np.hstack([Kx + Ks @ S, -Ks])
    else:
        A, B, K = p.A, p.B, Kx
    return LoopTransfer(A, B, -K, p.dt)
