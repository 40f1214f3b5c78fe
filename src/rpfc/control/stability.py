"""Closed-loop stability of PFC and RPFC (paper eqs. 50-53; docs/equations.md).

Both laws are linear, so the closed loop is a linear system whose eigenvalues decide
(on the design model; :func:`closed_loop` with ``plant=`` closes the same law on a true
plant ``(Ap, Bp)`` instead, the sliding variable's ``z`` still integrating the model):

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
from rpfc.control.diagnostics import DesignDiagnostics, design_diagnostics
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = [
    "ClosedLoopReport",
    "check_plant",
    "closed_loop",
    "rpfc_augmented",
]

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
        RPFC augmented matrices (eq. 50, with the true plant's ``Ap``, ``Bp`` in the rows
        of ``x``); None for PFC.
    verdict : str
        "STABLE", "MARGINAL" (spectral radius within ``tolerance`` of 1) or "UNSTABLE"
        (:func:`~rpfc.control.augmented.stability_verdict`).
    tolerance : float
        Half-width of the MARGINAL band (dimensionless).
    diagnostics : DesignDiagnostics or None
        Achieved time constants and bandwidth, design warnings.
    mismatched : bool
        True when the loop was closed on a plant other than the design model.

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
    diagnostics: DesignDiagnostics | None = None
    mismatched: bool = False

    def gain_norms(self) -> dict[str, float]:
        """Spectral norms of the gains (a size indicator for actuator demands).

        Returns
        -------
        dict of str to float
            ``"Kx"`` and ``"Kc"``, and ``"Fe"`` for RPFC: the largest singular value of
            each gain, in input units per state (or output) unit.
        """
        out = {"Kx": float(np.linalg.norm(self.Kx, 2)), "Kc": float(np.linalg.norm(self.Kc, 2))}
        if self.Fe is not None:
            out["Fe"] = float(np.linalg.norm(self.Fe, 2))
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (complex numbers as [re, im]).

        Returns
        -------
        dict
            ``kind``, ``dt`` (s), ``stable``, ``verdict``, ``tolerance``,
            ``spectral_radius``, ``eigenvalues`` ([re, im] pairs), ``continuous_poles``
            ([re, im] in 1/s and rad/s; re None for an eigenvalue at 0), ``Kx``, ``Kc``,
            ``gain_norms`` (:meth:`gain_norms`), ``mismatched``, and ``Fe`` (RPFC) and
            ``diagnostics`` when there are some.
        """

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
            "mismatched": self.mismatched,
        }
        if self.Fe is not None:
            out["Fe"] = self.Fe.tolist()
        if self.diagnostics is not None:
            out["diagnostics"] = self.diagnostics.to_dict()
        return out

    def __str__(self) -> str:
        band = {
            "STABLE": "",
            "MARGINAL": f", |rho - 1| <= {self.tolerance:g} is MARGINAL",
            "UNSTABLE": f", rho > 1 + {self.tolerance:g} is UNSTABLE",
        }[self.verdict]
        on = " on the true plant" if self.mismatched else ""
        lines = [
            f"{self.kind.upper()} closed loop{on}: {self.verdict} "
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
    controller: PFC | RPFC | PFCDesign | RPFCDesign,
    plant: DiscreteModel | None = None,
    *,
    tolerance: float = MARGINAL_TOLERANCE,
) -> ClosedLoopReport:
    """Closed-loop matrix, eigenvalues and stability verdict of a PFC or RPFC design.

    The verdict is linear: it holds in the unconstrained region only, i.e. while no input
    limit of the design (:mod:`rpfc.control.constraints`) is active.

    Parameters
    ----------
    controller : PFC, RPFC, PFCDesign or RPFCDesign
    plant : DiscreteModel, optional
        The true plant (same n, m and dt as the design model): the law designed on the
        model, run on it (model mismatch). Default: the design model (eqs. 50-53).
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

    The same law on a plant with 30 % more input gain:

    >>> true = DiscreteModel(m.A, 1.3 * m.B, m.C, m.dt)
    >>> closed_loop(PFC(m, (80, 90, 150), 0.2), true).mismatched
    True
    """
    design = controller.design if isinstance(controller, (PFC, RPFC)) else controller
    if not isinstance(design, (PFCDesign, RPFCDesign)):
        raise DesignError(
            f"closed_loop needs a PFC, RPFC or their design, got {type(controller).__name__}"
        )
    true = check_plant(design.model, plant)
    Ae: FloatArray | None
    Be: FloatArray | None
    Fe: FloatArray | None
    if isinstance(design, RPFCDesign):
        Ae, Be, Fe = augmented_matrices(
            true.A, true.B, design.switching_matrix, design.Kx, design.Ksigma
        )
        n = true.n
        Ae[n:, :n] = design.SAmI  # z integrates the model (37)
        Be[n:, :] = np.hstack([design.SB, np.zeros_like(design.SB)])
        matrix = Ae + Be @ Fe
        kind = "rpfc"
    else:
        matrix = true.A + true.B @ design.Kx
        Ae = Be = Fe = None
        kind = "pfc"
    eig = np.linalg.eigvals(matrix).astype(np.complex128)
    eig = eig[np.argsort(-np.abs(eig), kind="stable")]
    rho = float(np.max(np.abs(eig)))
    verdict = stability_verdict(rho, tolerance)
    dt = design.model.dt
    with np.errstate(divide="ignore"):
        logs = np.log(eig)  # log(0) = -inf + 0j
    # Divide the parts separately: complex division of -inf + 0j gives -inf + nan j.
    poles = (logs.real / dt + 1j * (logs.imag / dt)).astype(np.complex128)
    diagnostics = design_diagnostics(design, matrix, eig, plant=true)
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
        diagnostics=diagnostics,
        mismatched=plant is not None,
    )


def check_plant(model: DiscreteModel, plant: DiscreteModel | None) -> DiscreteModel:
    """The true plant: ``model`` by default; a given one must match its n, m and dt."""
    if plant is None:
        return model
    if not isinstance(plant, DiscreteModel):
        raise DesignError(f"plant must be a DiscreteModel, got {type(plant).__name__}")
    if (plant.n, plant.m) != (model.n, model.m):
        raise DesignError(
            f"plant must have the controller's n = {model.n} states and m = {model.m} inputs "
            f"(the law feeds back the full state), got n = {plant.n}, m = {plant.m}"
        )
    if not np.isclose(plant.dt, model.dt, rtol=1e-12, atol=0.0):
        raise DesignError(f"plant.dt = {plant.dt} s differs from the controller's {model.dt} s")
    return plant
