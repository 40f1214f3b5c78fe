"""What a PFC/RPFC design achieves beside what it asks for: :func:`design_diagnostics`.

The closed loop's time constants and bandwidth beside the requested T, and warnings with
the fix: a time constant without effect (eq. 18), a badly conditioned beta or gamma, and
coincidence points beyond the plant's dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.control.augmented import MARGINAL_TOLERANCE, augmented_matrices
from rpfc.control.pfc import PFCDesign
from rpfc.control.rpfc import RPFCDesign
from rpfc.linear import DiscreteModel

__all__ = [
    "CONDITION_WARNING",
    "DOMINANT_MULTIPLE",
    "LAMBDA_NO_EFFECT",
    "VISIBLE_SHARE",
    "DesignDiagnostics",
    "DesignWarning",
    "design_diagnostics",
]

FloatArray = NDArray[np.float64]

#: lambda(i_1) above this: the reference is all but reached at the first coincidence
#: point, so T has little effect on the closed loop (``i_1 dt / T > ln 20 = 3.0``).
LAMBDA_NO_EFFECT = 0.95
#: cond(beta) or cond(gamma) above this is reported as badly conditioned: double precision
#: keeps about 16 - log10(cond) digits, so half of them are gone (the design refuses a
#: condition number above ``max_condition``, 1e12 by default).
CONDITION_WARNING = 1e8
#: A mode is visible in the command-to-output step response when its amplitude there is
#: at least this share of the largest mode's (``output_time_constant``).
VISIBLE_SHARE = 0.01
#: A coincidence point later than this many dominant plant time constants lies beyond
#: the plant's dynamics: the open-loop step response is within exp(-3) = 5 % of its
#: final value there.
DOMINANT_MULTIPLE = 3.0


@dataclass(frozen=True)
class DesignWarning:
    """One finding of :func:`design_diagnostics`.

    Attributes
    ----------
    code : str
        "time-constant-no-effect", "sigma-time-constant-no-effect",
        "beta-conditioning", "gamma-conditioning" or "point-beyond-dynamics".
    message : str
        What is wrong, with the numbers.
    suggestion : str
        The change that removes it.
    """

    code: str
    message: str
    suggestion: str

    def __str__(self) -> str:
        return f"warning: {self.message}; {self.suggestion}"


@dataclass(frozen=True, eq=False)
class DesignDiagnostics:
    """What a PFC/RPFC design achieves beside what it asks for (:func:`design_diagnostics`).

    Attributes
    ----------
    requested_time_constant : float
        T, s.
    lambda_first : float
        ``lambda(i_1) = 1 - exp(-i_1 dt / T)`` (eq. 18) at the first coincidence point.
    time_constants : tuple of float
        Achieved closed-loop time constants ``-1 / Re(s)``, ``s = log(z) / dt``, slowest
        first, one per real pole or complex pair, s (``inf``: a pole within the MARGINAL
        band of the unit circle or outside it: no decay).
    dominant_time_constant : float
        The slowest of them, s (``inf`` for a loop that is not STABLE).
    output_time_constant : float or None
        The slowest time constant among the modes visible in the command-to-output step
        response (amplitude at least ``VISIBLE_SHARE`` of the largest mode's), s; None
        when the modes cannot be separated (a defective closed-loop matrix).
    bandwidth : tuple of (float or None)
        Per output channel, the -3 dB frequency of the command-to-output response
        ``yc_i -> y_i``, rad/s (None: no finite DC gain, or still above -3 dB at the
        Nyquist frequency pi / dt).
    reference_bandwidth : float
        ``1 / T``, rad/s: the bandwidth of the first-order reference trajectory.
    plant_time_constant : float or None
        Dominant time constant of the plant ``-dt / log|z|`` of its slowest mode, s; None
        for an integrating or unstable plant (no final value of the step response).
    sigma_time_constant, sigma_lambda_first : float or None
        RPFC: T_sigma (s) and ``lambda_sigma`` at the first sigma point; None for PFC.
    warnings : tuple of DesignWarning
    """

    requested_time_constant: float
    lambda_first: float
    time_constants: tuple[float, ...]
    dominant_time_constant: float
    bandwidth: tuple[float | None, ...]
    reference_bandwidth: float
    plant_time_constant: float | None
    sigma_time_constant: float | None
    sigma_lambda_first: float | None
    warnings: tuple[DesignWarning, ...]
    output_time_constant: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (``inf`` as None)."""

        def fin(v: float | None) -> float | None:
            return None if v is None or not np.isfinite(v) else float(v)

        return {
            "requested_time_constant": self.requested_time_constant,
            "lambda_first": self.lambda_first,
            "time_constants": [fin(v) for v in self.time_constants],
            "dominant_time_constant": fin(self.dominant_time_constant),
            "output_time_constant": fin(self.output_time_constant),
            "bandwidth": [fin(v) for v in self.bandwidth],
            "reference_bandwidth": self.reference_bandwidth,
            "plant_time_constant": fin(self.plant_time_constant),
            "sigma_time_constant": self.sigma_time_constant,
            "sigma_lambda_first": self.sigma_lambda_first,
            "warnings": [
                {"code": w.code, "message": w.message, "suggestion": w.suggestion}
                for w in self.warnings
            ],
        }

    def __str__(self) -> str:
        taus = ", ".join(f"{v:.4g}" for v in self.time_constants[:4])
        more = ", ..." if len(self.time_constants) > 4 else ""
        bws = ", ".join("-" if b is None else f"{b:.4g}" for b in self.bandwidth)
        plant = (
            "integrating or unstable"
            if self.plant_time_constant is None
            else f"{self.plant_time_constant:.4g} s"
        )
        if np.isfinite(self.dominant_time_constant):
            dominant = f"dominant time constant {self.dominant_time_constant:.4g} s"
            if self.output_time_constant is not None and not np.isclose(
                self.output_time_constant, self.dominant_time_constant, rtol=1e-6
            ):
                dominant += f" ({self.output_time_constant:.4g} s in the output yc -> y)"
            achieved = f"{dominant}, bandwidth (-3 dB, yc -> y) [{bws}] rad/s"
        else:
            achieved = "no time constant (a mode on or outside the unit circle: no decay)"
        lines = [
            f"  requested T = {self.requested_time_constant:g} s "
            f"(lambda(i1) = {self.lambda_first:.4f}, reference bandwidth 1/T = "
            f"{self.reference_bandwidth:.4g} rad/s); achieved: {achieved}",
            f"  closed-loop time constants [{taus}{more}] s; plant dominant time constant {plant}",
        ]
        lines += [f"  {w}" for w in self.warnings]
        return "\n".join(lines)


def _tau(r: float, dt: float) -> float:
    """``-dt / log r``, s; inf within the MARGINAL band of 1 or beyond it."""
    if r >= 1.0 - MARGINAL_TOLERANCE:
        return float("inf")
    return 0.0 if r == 0.0 else -dt / float(np.log(r))


def _time_constants(eig: NDArray[np.complex128], dt: float) -> tuple[float, ...]:
    out: list[float] = []
    for z in eig:
        if z.imag < 0:
            continue  # one per complex pair
        tau = _tau(abs(z), dt)
        if not any(np.isclose(tau, v, rtol=1e-6, atol=0.0) for v in out):
            out.append(tau)  # a repeated mode (one per channel) is listed once
    return tuple(sorted(out, reverse=True))


def _bandwidth(F: FloatArray, G: FloatArray, H: FloatArray, dt: float) -> tuple[float | None, ...]:
    """-3 dB frequency of each ``yc_i -> y_i`` of ``s+ = F s + G yc, y = H s`` (rad/s)."""
    n, m = F.shape[0], G.shape[1]
    w = np.geomspace(1e-4 / dt, np.pi / dt, 800)
    eye = np.eye(n)
    try:
        dc = H @ np.linalg.solve(eye - F, G)
        resp = np.abs(
            np.einsum(
                "ij,wjk->wik",
                H,
                np.linalg.solve(np.exp(1j * w * dt)[:, None, None] * eye[None] - F[None], G),
            )
        )
    except np.linalg.LinAlgError:
        return (None,) * m
    out: list[float | None] = []
    for i in range(m):
        g0 = abs(dc[i, i])
        if not np.isfinite(g0) or g0 < 1e-12:
            out.append(None)
            continue
        below = np.flatnonzero(resp[:, i, i] < g0 / np.sqrt(2.0))
        out.append(float(w[below[0]]) if below.size else None)
    return tuple(out)


def _output_time_constant(F: FloatArray, G: FloatArray, H: FloatArray, dt: float) -> float | None:
    """Slowest mode of ``s+ = F s + G yc, y = H s`` whose step-response amplitude
    ``|H v_i| |w_i G| / |1 - z_i|`` is at least ``VISIBLE_SHARE`` of the largest, s."""
    try:
        z, V = np.linalg.eig(F)
        if np.linalg.cond(V) > 1e10:
            return None
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return None
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # inf: kept below
        amp = np.linalg.norm(H @ V, axis=0) * np.linalg.norm(W @ G, axis=1) / np.abs(1.0 - z)
    amp = np.where(np.isfinite(amp), amp, np.inf)
    if amp.size == 0 or not np.any(amp > 0):
        return None
    keep = amp >= VISIBLE_SHARE * np.max(amp)
    return max(_tau(float(abs(v)), dt) for v in z[keep])


def _plant_time_constant(A: FloatArray, dt: float) -> float | None:
    r = float(np.max(np.abs(np.linalg.eigvals(A))))
    if r >= 1.0 - 1e-9:
        return None
    return 0.0 if r == 0.0 else -dt / float(np.log(r))


def _no_effect(code: str, what: str, T: float, points: tuple[int, ...], dt: float) -> DesignWarning:
    name = "T" if what == "time_constant" else "T_sigma"
    i1 = points[0]
    lam = 1.0 - np.exp(-i1 * dt / T)
    prefix = "" if what == "time_constant" else "sigma_"
    return DesignWarning(
        code,
        f"{name} has little effect on the closed loop: lambda(i1) = 1 - exp(-{i1} * {dt:g} / "
        f"{T:g}) = {lam:.4f} > {LAMBDA_NO_EFFECT} (i1 dt / {name} = {i1 * dt / T:.3g} > ln 20 = "
        f"3.0), the reference is all but reached at the first coincidence point",
        f"raise {prefix}time_constant above {i1 * dt / np.log(20.0):.4g} s (e.g. "
        f"{i1 * dt:.4g} s = i1 dt: lambda = 0.63), or lower the first {prefix}coincidence "
        f"point below {int(np.floor(T * np.log(20.0) / dt)) + 1} samples (e.g. "
        f"{max(1, round(T / dt))} = T / dt: lambda = 0.63)",
    )


def _conditioning(code: str, what: str, cond: float, points_key: str) -> DesignWarning:
    return DesignWarning(
        code,
        f"cond({what}) = {cond:.3g} > {CONDITION_WARNING:g}: {what} is badly conditioned "
        f"(about {max(0.0, 16.0 - np.log10(cond)):.0f} of 16 digits left in {what}^-1)",
        f"spread {points_key} further apart or use fewer of them (fewer basis functions)",
    )


def design_diagnostics(
    design: PFCDesign | RPFCDesign,
    matrix: FloatArray | None = None,
    eigenvalues: NDArray[np.complex128] | None = None,
    plant: DiscreteModel | None = None,
) -> DesignDiagnostics:
    """Achieved time constants and bandwidth of a design, and warnings with the fix.

    Warnings (:class:`DesignWarning`): ``lambda(i_1) > LAMBDA_NO_EFFECT`` (T has almost
    no effect; likewise T_sigma of an RPFC with the "decay" or "printed" reading),
    ``cond(beta)`` or ``cond(gamma) > CONDITION_WARNING``, and a coincidence point later
    than ``DOMINANT_MULTIPLE`` dominant time constants of a stable plant.

    Parameters
    ----------
    design : PFCDesign or RPFCDesign
    matrix, eigenvalues : ndarray, optional
        The closed-loop matrix and its eigenvalues when already computed.
    plant : DiscreteModel, optional
        The true plant the loop runs on (default the design model): the achieved time
        constants and bandwidth are those of the loop on it.

    Examples
    --------
    The paper's points on a double integrator: T = 0.2 s is not the loop's speed.

    >>> from rpfc import DiscreteModel, design_pfc
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> d = design_diagnostics(design_pfc(m, (80, 90, 150), 0.2))
    >>> [w.code for w in d.warnings], round(d.lambda_first, 4)
    (['time-constant-no-effect'], 0.9817)
    >>> round(d.dominant_time_constant, 3)  # |z| = 0.9701 of 0.9699 +- 0.0176j
    0.33
    """
    model = design.model
    true = model if plant is None else plant
    dt = model.dt
    if isinstance(design, RPFCDesign):
        pfc = design.pfc
        if matrix is None:
            Ae, Be, Fe = augmented_matrices(
                true.A, true.B, design.switching_matrix, design.Kx, design.Ksigma
            )
            matrix = Ae + Be @ Fe
            matrix[true.n :, : true.n] = design.SAmI + design.SB @ design.Kx  # (37): model
        m = model.m
        G = np.vstack([true.B @ pfc.Kc, design.SB @ pfc.Kc])  # yc enters through u0 (22)
        H = np.hstack([true.C, np.zeros((m, m))])
    else:
        pfc = design
        if matrix is None:
            matrix = true.A + true.B @ design.Kx
        G, H = true.B @ design.Kc, true.C
    if eigenvalues is None:
        eigenvalues = np.linalg.eigvals(matrix).astype(np.complex128)
    T = float(pfc.time_constant)
    points = tuple(pfc.coincidence_points)
    found: list[DesignWarning] = []
    lam1 = float(pfc.lam[0])
    if lam1 > LAMBDA_NO_EFFECT:
        found.append(_no_effect("time-constant-no-effect", "time_constant", T, points, dt))
    if pfc.beta_condition > CONDITION_WARNING:
        found.append(
            _conditioning("beta-conditioning", "beta", pfc.beta_condition, "coincidence_points")
        )
    sigma_T: float | None = None
    sigma_lam: float | None = None
    if isinstance(design, RPFCDesign):
        spoints = tuple(design.sigma_coincidence_points)
        sigma_T = float(design.sigma_time_constant)
        sigma_lam = float(1.0 - np.exp(-spoints[0] * dt / sigma_T))
        if design.sigma_reference != "zero" and sigma_lam > LAMBDA_NO_EFFECT:
            found.append(
                _no_effect(
                    "sigma-time-constant-no-effect", "sigma_time_constant", sigma_T, spoints, dt
                )
            )
        if design.gamma_condition > CONDITION_WARNING:
            found.append(
                _conditioning(
                    "gamma-conditioning",
                    "gamma",
                    design.gamma_condition,
                    "sigma_coincidence_points",
                )
            )
    tau_p = _plant_time_constant(true.A, dt)
    if tau_p is not None:
        limit = DOMINANT_MULTIPLE * tau_p
        late = [i for i in points if i * dt > limit]
        if late:
            found.append(
                DesignWarning(
                    "point-beyond-dynamics",
                    f"coincidence point(s) {tuple(late)} (samples) lie beyond the plant's "
                    f"dominant dynamics: later than {DOMINANT_MULTIPLE:g} x its time constant "
                    f"{tau_p:.4g} s = {int(np.floor(limit / dt))} samples, where its open-loop "
                    "step response is within 5 % of its final value (the loop then tends to "
                    "the open-loop speed, whatever T)",
                    f"place the points at or before {int(np.floor(limit / dt))} samples, e.g. "
                    "where the open-loop step response reaches 50 % of its final value "
                    "(rpfc.tuning.starting_design)",
                )
            )
    taus = _time_constants(eigenvalues, dt)
    return DesignDiagnostics(
        requested_time_constant=T,
        lambda_first=lam1,
        time_constants=taus,
        dominant_time_constant=taus[0] if taus else 0.0,
        output_time_constant=_output_time_constant(np.asarray(matrix), G, H, dt),
        bandwidth=_bandwidth(np.asarray(matrix), G, H, dt),
        reference_bandwidth=1.0 / T,
        plant_time_constant=tau_p,
        sigma_time_constant=sigma_T,
        sigma_lambda_first=sigma_lam,
        warnings=tuple(found),
    )
