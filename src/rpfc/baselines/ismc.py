"""Integral sliding-mode control on the same switching function as RPFC.

    u = u0 + u1,  u0 = the PFC law,  sigma = S x - z,  z(k+1) = z(k) + S[(A - I) x + B u0]
    u1 = (S B)^-1 [ -q dt sigma - eps dt sw(sigma) ]          (Gao's discrete reaching law)

so that on the model ``sigma(k+1) = (1 - q dt) sigma(k) - eps dt sw(sigma(k))`` (plus the
matched disturbance ``S B d``). ``sw`` is ``sign`` (the classic law, which chatters with
amplitude ``eps dt``) or, with a boundary layer ``phi``, ``sat(sigma / phi)``.
Reference: W. Gao, Y. Wang, A. Homaifa, "Discrete-time variable structure control
systems", IEEE Trans. Ind. Electron. 42(2), 1995.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.control.pfc import PFCDesign, check_vector, pfc_step
from rpfc.control.rpfc import RPFCState
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel, as_matrix

__all__ = ["ISMCDesign", "design_ismc"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ISMCDesign:
    """Integral sliding-mode controller.

    Attributes
    ----------
    pfc : PFCDesign
        The nominal law u0.
    switching_matrix : ndarray
    reaching_rate : float
        q, 1/s.
    switching_gain : float
        eps, units of sigma per s.
    boundary_layer : float or None
        phi (None: the sign function).
    SB, SB_inv : ndarray, shape (m, m)
        ``S B`` and its inverse.
    SAmI : ndarray, shape (m, n)
        ``S (A - I)``.

    Examples
    --------
    At the reset sigma is zero, so the sliding part u1 vanishes and u = u0 (PFC); a state
    the model did not predict (here a velocity of 0.1 since the reset at rest) gives
    ``sigma = S x - z = 1`` and the reaching law
    ``u1 = (S B)^-1 (-q dt - eps dt) = -0.07 / 0.10005``:

    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_ismc(design_pfc(m, (80, 90, 150), 0.2), [[1.0, 10.0]], 2.0, 5.0)
    >>> u, s = d.step(d.initial_state([0.0, 0.0]), [0.0, 0.0], [1.0])
    >>> bool(np.allclose(u, d.Kc @ [1.0])), s.u1.tolist()
    (True, [0.0])
    >>> u, s = d.step(d.initial_state([0.0, 0.0]), [0.0, 0.1], [0.0])
    >>> round(float(s.sigma[0]), 6), round(float(s.u1[0]), 4)
    (1.0, -0.6997)
    """

    pfc: PFCDesign
    switching_matrix: FloatArray
    reaching_rate: float
    switching_gain: float
    boundary_layer: float | None
    SB_inv: FloatArray
    SAmI: FloatArray
    SB: FloatArray

    #: States carry u0, u1 and sigma (see :class:`~rpfc.control.law.LoopLaw`).
    records_sliding: ClassVar[bool] = True

    @property
    def model(self) -> DiscreteModel:
        """The prediction model."""
        return self.pfc.model

    @property
    def Kx(self) -> FloatArray:
        """u0 state gain."""
        return self.pfc.Kx

    @property
    def Kc(self) -> FloatArray:
        """u0 command gain."""
        return self.pfc.Kc

    def initial_state(self, x0: ArrayLike) -> RPFCState:
        """z(0) = S x(0).

        Parameters
        ----------
        x0 : array_like, shape (n,)
            The measured state at the reset, in the model's units.

        Returns
        -------
        RPFCState
            The state the first :meth:`step` takes.
        """
        x = check_vector(x0, self.model.n, "x0")
        zero = np.zeros(self.model.m)
        return RPFCState(z=self.switching_matrix @ x, u0=zero, u1=zero, sigma=zero)

    def step(
        self, state: RPFCState, x: ArrayLike, yc: ArrayLike, *, check: bool = True
    ) -> tuple[FloatArray, RPFCState]:
        """One ISMC step (pure: returns the new state).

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
        if check:
            x = check_vector(x, self.model.n, "x")
            yc = check_vector(yc, self.model.m, "yc")
        xv = np.asarray(x, dtype=float)
        u0, _ = pfc_step(self.pfc, None, xv, yc, check=False)
        sigma = self.switching_matrix @ xv - state.z
        if self.boundary_layer is None:
            sw = np.sign(sigma)
        else:
            sw = np.clip(sigma / self.boundary_layer, -1.0, 1.0)
        dt = self.model.dt
        u1 = self.SB_inv @ (-self.reaching_rate * dt * sigma - self.switching_gain * dt * sw)
        z = state.z + self.SAmI @ xv + self.SB @ u0
        return u0 + u1, RPFCState(z=z, u0=u0, u1=u1, sigma=sigma)


def design_ismc(
    pfc: PFCDesign,
    switching_matrix: ArrayLike,
    reaching_rate: float,
    switching_gain: float,
    boundary_layer: float | None = None,
) -> ISMCDesign:
    """Build an ISMC on the PFC nominal law and the switching matrix S.

    Parameters
    ----------
    pfc : PFCDesign
        The nominal law u0 (its model is the loop's).
    switching_matrix : array_like, shape (m, n)
        S of ``sigma = S x - z``; ``S B`` must be invertible.
    reaching_rate : float
        q, 1/s.
    switching_gain : float
        eps, units of sigma per s.
    boundary_layer : float, optional
        phi, units of sigma (None: the sign function).

    Returns
    -------
    ISMCDesign
        The controller.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_ismc(design_pfc(m, (80, 90, 150), 0.2), [[1.0, 10.0]], 2.0, 5.0)
    >>> d.boundary_layer is None
    True
    """
    model = pfc.model
    S = as_matrix(switching_matrix, "switching_matrix")
    if S.shape != (model.m, model.n):
        raise DesignError(f"switching_matrix must have shape ({model.m}, {model.n})")
    SB = S @ model.B
    if np.linalg.matrix_rank(SB) < model.m:
        raise DesignError("switching_matrix S gives a singular S B")
    if not (reaching_rate >= 0 and reaching_rate * model.dt < 1):
        raise DesignError(f"reaching_rate must be in [0, 1/dt), got {reaching_rate!r}")
    if not switching_gain >= 0:
        raise DesignError(f"switching_gain must be >= 0, got {switching_gain!r}")
    if boundary_layer is not None and not boundary_layer > 0:
        raise DesignError(f"boundary_layer must be positive, got {boundary_layer!r}")
    return ISMCDesign(
        pfc=pfc,
        switching_matrix=S,
        reaching_rate=float(reaching_rate),
        switching_gain=float(switching_gain),
        boundary_layer=boundary_layer,
        SB_inv=cast(FloatArray, np.linalg.inv(SB)),
        SAmI=S @ (model.A - np.eye(model.n)),
        SB=SB,
    )
