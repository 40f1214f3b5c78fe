"""Closed-loop stability of PFC and RPFC (paper eqs. 50-53; docs/equations.md).

Both laws are linear, so the closed loop is a linear system whose eigenvalues decide:

    PFC:   x(k+1) = (A + B Kx) x(k)                       (yc = 0)
    RPFC:  [x; z](k+1) = (Ae + Be Fe) [x; z](k)                                  (50)-(53)
           Ae = [A, 0; S (A - I), I],   Be = [B, B; S B, 0]
           Fe = [Kx, 0; Ksigma S, -Ksigma]                                        (51)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.control.augmented import MARGINAL_TOLERANCE, augmented_matrices, stability_verdict
from rpfc.control.controllers import PFC, RPFC
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError

__all__ = ["ClosedLoopReport", "closed_loop", "rpfc_augmented"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ClosedLoopReport:
    """Result of :func:`closed_loop`.

    Attributes
    ----------
    kind : str
        "pfc" or "rpfc".
    matrix : ndarray
        ``A + B Kx`` (PFC) or ``Ae + Be Fe`` (RPFC).
    eigenvalues : ndarray (complex)
        Sorted by decreasing magnitude.
    spectral_radius : float
    stable : bool
        True iff the verdict is STABLE: every eigenvalue has magnitude below
        ``1 - tolerance`` (eq. 53 with a margin for rounding).
    continuous_poles : ndarray (complex)
        ``log(eig) / dt`` (``-inf`` for an eigenvalue at 0).
    dt : float
    Kx, Kc : ndarray
        u0 gains.
    Fe : ndarray or None
        RPFC feedback on ``[x; z]`` (eq. 52); None for PFC.
    Ae, Be : ndarray or None
        RPFC augmented matrices (eq. 50); None for PFC.
    verdict : str
        "STABLE", "MARGINAL" (spectral radius within ``tolerance`` of 1) or "UNSTABLE"
        (:func:`~rpfc.control.augmented.stability_verdict`).
    tolerance : float
        Half-width of the MARGINAL band (dimensionless).

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_rpfc
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> rep = closed_loop(design_rpfc(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5))
    >>> rep.kind, rep.stable, rep.matrix.shape, rep.Fe.shape
    ('rpfc', True, (3, 3), (2, 3))
    >>> bool(rep.spectral_radius == abs(rep.eigenvalues[0])), sorted(rep.gain_norms())
    (True, ['Fe', 'Kc', 'Kx'])
    >>> str(rep).splitlines()[0]
    'RPFC closed loop: STABLE (spectral radius ..., dt = 0.01 s)'
    """

    kind: str
    matrix: FloatArray
    eigenvalues: NDArray[np.complex128]
    spectral_radius: float
    stable: bool
    continuous_poles: NDArray[np.complex128]
    dt: float
    Kx: FloatArray
    Kc: FloatArray
    Fe: FloatArray | None = None
    Ae: FloatArray | None = None
    Be: FloatArray | None = None
    verdict: str = "STABLE"
    tolerance: float = MARGINAL_TOLERANCE

    def gain_norms(self) -> dict[str, float]:
        """Spectral norms of the gains (a size indicator for actuator demands)."""
        out = {"Kx": float(np.linalg.norm(self.Kx, 2)), "Kc": float(np.linalg.norm(self.Kc, 2))}
        if self.Fe is not None:
            out["Fe"] = float(np.linalg.norm(self.Fe, 2))
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (complex numbers as [re, im])."""

        def cplx(a: NDArray[np.complex128]) -> list[list[float]]:
            return [[float(z.real), float(z.imag)] for z in a]

        out: dict[str, Any] = {
            "kind": self.kind,
            "dt": self.dt,
            "stable": self.stable,
            "verdict": self.verdict,
            "tolerance": self.tolerance,
            "spectral_radius": self.spectral_radius,
            "eigenvalues": cplx(self.eigenvalues),
            "continuous_poles": [
                [float(p.real) if np.isfinite(p.real) else None, float(p.imag)]
                for p in self.continuous_poles
            ],
            "Kx": self.Kx.tolist(),
            "Kc": self.Kc.tolist(),
            "gain_norms": self.gain_norms(),
        }
        if self.Fe is not None:
            out["Fe"] = self.Fe.tolist()
        return out

    def __str__(self) -> str:
        band = "" if self.verdict == "STABLE" else f", |rho - 1| <= {self.tolerance:g} is MARGINAL"
        lines = [
            f"{self.kind.upper()} closed loop: {self.verdict} "
            f"(spectral radius {self.spectral_radius:.6f}, dt = {self.dt:g} s{band})",
            f"  {'|z|':>10} {'eigenvalue':>28} {'s = log(z)/dt [1/s]':>30}",
        ]
        for z, s in zip(self.eigenvalues, self.continuous_poles, strict=True):
            zs = f"{z.real:+.6f} {z.imag:+.6f}j"
            ss = f"{s.real:+.4f} {s.imag:+.4f}j" if np.isfinite(s.real) else "-inf"
            lines.append(f"  {abs(z):10.6f} {zs:>28} {ss:>30}")
        norms = ", ".join(f"||{k}|| = {v:.4g}" for k, v in self.gain_norms().items())
        lines.append(f"  gains: {norms}")
        return "\n".join(lines)


def rpfc_augmented(design: RPFCDesign) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``Ae``, ``Be`` (eq. 50) and ``Fe`` (eq. 51) of an RPFC design.

    Examples
    --------
    >>> from rpfc import DiscreteModel, design_rpfc
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_rpfc(m, (80, 90, 150), 0.2, [[1.0, 10.0]], (100, 110, 200), 0.5)
    >>> [a.shape for a in rpfc_augmented(d)]
    [(3, 3), (3, 2), (2, 3)]
    """
    model = design.model
    return augmented_matrices(model.A, model.B, design.switching_matrix, design.Kx, design.Ksigma)


def closed_loop(
    controller: PFC | RPFC | PFCDesign | RPFCDesign, *, tolerance: float = MARGINAL_TOLERANCE
) -> ClosedLoopReport:
    """Closed-loop matrix, eigenvalues and stability verdict of a PFC or RPFC design.

    The verdict is linear: it holds in the unconstrained region only, i.e. while no input
    limit of the design (:mod:`rpfc.control.constraints`) is active.

    Parameters
    ----------
    controller : PFC, RPFC, PFCDesign or RPFCDesign
    tolerance : float, optional
        A spectral radius within ``tolerance`` of 1 is MARGINAL (dimensionless, >= 0).

    Returns
    -------
    ClosedLoopReport

    Examples
    --------
    >>> from rpfc import DiscreteModel, PFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> rep = closed_loop(PFC(m, (80, 90, 150), 0.2))
    >>> rep.stable, rep.matrix.shape
    (True, (2, 2))
    """
    design = controller.design if isinstance(controller, (PFC, RPFC)) else controller
    Ae: FloatArray | None
    Be: FloatArray | None
    Fe: FloatArray | None
    if isinstance(design, RPFCDesign):
        Ae, Be, Fe = rpfc_augmented(design)
        matrix = Ae + Be @ Fe
        kind = "rpfc"
    elif isinstance(design, PFCDesign):
        matrix = design.model.A + design.model.B @ design.Kx
        Ae = Be = Fe = None
        kind = "pfc"
    else:
        raise DesignError(
            f"closed_loop needs a PFC, RPFC or their design, got {type(controller).__name__}"
        )
    eig = np.linalg.eigvals(matrix).astype(np.complex128)
    eig = eig[np.argsort(-np.abs(eig), kind="stable")]
    rho = float(np.max(np.abs(eig)))
    verdict = stability_verdict(rho, tolerance)
    dt = design.model.dt
    with np.errstate(divide="ignore"):
        logs = np.log(eig)  # log(0) = -inf + 0j
    # Divide the parts separately: complex division of -inf + 0j gives -inf + nan j.
    poles = (logs.real / dt + 1j * (logs.imag / dt)).astype(np.complex128)
    return ClosedLoopReport(
        kind=kind,
        matrix=matrix,
        eigenvalues=eig,
        spectral_radius=rho,
        stable=verdict == "STABLE",
        continuous_poles=poles,
        dt=dt,
        Kx=np.asarray(design.Kx),
        Kc=np.asarray(design.Kc),
        Fe=Fe,
        Ae=Ae,
        Be=Be,
        verdict=verdict,
        tolerance=float(tolerance),
    )
