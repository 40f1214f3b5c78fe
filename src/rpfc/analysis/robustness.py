"""Robustness of the linear loop, broken at the plant input (eqs. 50-53 opened at u).

With the plant input ``v`` cut from the controller's output ``u`` (``yc = 0``), the
open loop on ``s = [x; z]`` (``x`` for PFC) is

    s(k+1) = Ao s + Bo v,   u = Ko s,      Ao = [Ap, 0; S (A - I) + S B Kx, I],  Bo = [Bp; 0]
                                           Ko = [Kx + Ksigma S, -Ksigma]

and the loop transfer, in python-control's negative-feedback convention, is
``L(z) = -Ko (z I - Ao)^-1 Bo`` (m x m); closing ``v = u`` gives back the closed loop.

* Per channel ``i`` (loop-at-a-time, the other channels closed): the SISO loop ``L_i``,
  its gain margins (upper and lower), phase margin, delay margin, stability margin and
  disk margin on the whole unit circle, ``z = 1`` and ``z = -1`` included
  (:mod:`rpfc.analysis.margins`; ``control.stability_margins`` defines them the same way
  but stops short of the Nyquist frequency).
* The whole loop: ``S = (I + L)^-1``, ``T = I - S``; ``Ms = max sigma_max(S)``,
  ``Mt = max sigma_max(T)``; and the multiloop disk margin (balanced, skew 0): the
  smallest ``alpha = 1 / mu(S - I/2)`` over frequency, mu for one complex scalar per
  input channel, as ``control.disk_margins`` computes it (whose MIMO case needs slycot;
  here the D-scaled upper bound ``min_D sigma_max(D M D^-1)`` is minimised directly, a
  convex problem in ``log D``; for two or three channels it is mu itself).

Frequencies are in rad/s, on ``[0, pi / dt]``; margins in dB and degrees.

Margins belong to a stable loop: the report carries the verdict of the loop it measured
(on the given plant) and, unless it is STABLE, prints no margin and exports them as
null (a margin of an unstable or marginal loop does not say how far it is from
instability).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

from rpfc.analysis.margins import (
    ChannelMargins,
    default_omega,
    disk_margin_from_alpha,
    frequency_grid,
    siso_margins,
)
from rpfc.analysis.transfer import LoopTransfer, loop_transfer
from rpfc.control.augmented import MARGINAL_TOLERANCE, stability_verdict
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = [
    "RobustnessReport",
    "robustness",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
#: Frequencies in rad/s (anything :func:`numpy.asarray` takes).
ArrayLikeFloat = Any


def _mu_upper(M: NDArray[np.complexfloating[Any, Any]]) -> float:
    """``min_D sigma_max(D M D^-1)`` over positive diagonal D (one complex scalar per channel)."""
    m = M.shape[0]
    if m == 1:
        return float(abs(M[0, 0]))

    def f(logd: FloatArray) -> float:
        d = np.exp(np.concatenate([[0.0], logd]))
        return float(np.linalg.norm(d[:, None] * M / d[None, :], 2))

    x0 = np.zeros(m - 1)
    if m == 2:
        res = scipy.optimize.minimize_scalar(
            lambda v: f(np.array([v])), bracket=(-1.0, 1.0), tol=1e-12
        )
        return float(min(res.fun, f(x0)))
    best = scipy.optimize.minimize(
        f, x0, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-13, "maxiter": 4000}
    )
    return float(min(best.fun, f(x0)))


def _peak_mu(M: NDArray[np.complexfloating[Any, Any]]) -> tuple[float, int]:
    """``max_k mu(M[k])`` over the grid and its index; the D-scaled bound at each frequency
    is at most ``sigma_max(M[k])``, so frequencies are visited by decreasing sigma_max and
    the search stops when that bound falls below the best value found (the same maximum,
    sooner)."""
    upper = np.linalg.norm(M, 2, axis=(1, 2))
    best, at = 0.0, 0
    for k in np.argsort(-upper, kind="stable"):
        if upper[k] <= best:
            break
        v = _mu_upper(M[k])
        if v > best:
            best, at = v, int(k)
    return best, at


@dataclass(frozen=True, eq=False)
class RobustnessReport:
    """Result of :func:`robustness`.

    Attributes
    ----------
    loop : LoopTransfer
    omega : ndarray
        The frequency grid, rad/s (with 0, pi / dt and points near the loop's poles).
    channels : tuple of ChannelMargins
    Ms, Mt : float
        Peaks of ``sigma_max(S)`` and ``sigma_max(T)`` (dimensionless).
    disk_margin, disk_gain_margin, disk_phase_margin : float
        Multiloop (all channels at once) balanced disk margin, dB, degrees.
    verdict : str
        "STABLE", "MARGINAL" or "UNSTABLE": of the closed loop ``Ao - Bo Co`` the margins
        were measured on. Margins are meaningful only when it is STABLE
        (:attr:`meaningful`).
    spectral_radius : float
        Of that closed loop.
    disk_frequency : float or None
        Where the multiloop disk margin is reached, rad/s.
    """

    loop: LoopTransfer
    omega: FloatArray
    channels: tuple[ChannelMargins, ...]
    Ms: float
    Mt: float
    disk_margin: float
    disk_gain_margin: float
    disk_phase_margin: float
    verdict: str = "STABLE"
    spectral_radius: float = 0.0
    disk_frequency: float | None = None

    @property
    def meaningful(self) -> bool:
        """True iff the loop is STABLE, so that its margins say how far it is from
        instability."""
        return self.verdict == "STABLE"

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (``None`` for an infinite margin; every margin None and
        ``margins_meaningful`` false unless the loop is STABLE).

        Returns
        -------
        dict
            ``verdict``, ``spectral_radius``, ``margins_meaningful``, the peaks ``Ms`` and
            ``Mt``, the disk margin (its gain margin in dB, phase margin in deg) and
            ``channels``: per loop-broken channel the gain margins (dB), phase margin
            (deg), delay margin (s and samples), stability margin, crossover frequencies
            (rad/s) and disk margins.
        """

        def num(v: float | None) -> float | None:
            if not self.meaningful:
                return None
            return None if v is None or not np.isfinite(v) else float(v)

        return {
            "verdict": self.verdict,
            "spectral_radius": float(self.spectral_radius),
            "margins_meaningful": self.meaningful,
            "Ms": num(self.Ms),
            "Mt": num(self.Mt),
            "disk_margin": num(self.disk_margin),
            "disk_gain_margin_db": num(self.disk_gain_margin),
            "disk_phase_margin_deg": num(self.disk_phase_margin),
            "channels": [
                {
                    "gain_margin_db": num(c.gain_margin_db),
                    "upper_gain_margin_db": num(c.upper_gain_margin_db),
                    "lower_gain_margin_db": num(c.lower_gain_margin_db),
                    "phase_margin_deg": num(c.phase_margin),
                    "delay_margin_s": num(c.delay_margin),
                    "delay_margin_samples": num(c.delay_margin_samples),
                    "delay_samples_tolerated": c.delay_samples_tolerated
                    if self.meaningful
                    else None,
                    "stability_margin": num(c.stability_margin),
                    "phase_crossover_rad_s": num(c.phase_crossover),
                    "gain_crossover_rad_s": num(c.gain_crossover),
                    "disk_margin": num(c.disk_margin),
                    "disk_gain_margin_db": num(c.disk_gain_margin),
                    "disk_phase_margin_deg": num(c.disk_phase_margin),
                }
                for c in self.channels
            ],
        }

    def __str__(self) -> str:
        def f(v: float | None, unit: str = "") -> str:
            if v is None:
                return "-"
            return ("inf" if v > 0 else "-inf") if not np.isfinite(v) else f"{v:.4g}{unit}"

        head = "Robustness (loop broken at the plant input):"
        if not self.meaningful:
            return (
                f"{head}\n  no margins: this closed loop is {self.verdict} (spectral radius "
                f"{self.spectral_radius:.6g}); gain, phase, delay and disk margins measure the "
                "distance of a STABLE loop from instability and mean nothing here"
            )
        lines = [
            head,
            f"  Ms = {f(self.Ms)}, Mt = {f(self.Mt)}; multiloop disk margin alpha = "
            f"{f(self.disk_margin)} ({f(self.disk_gain_margin, ' dB')}, "
            f"{f(self.disk_phase_margin, ' deg')})",
        ]
        for i, c in enumerate(self.channels):
            both = (
                f" (upper {f(c.upper_gain_margin_db, ' dB')}, lower "
                f"{f(c.lower_gain_margin_db, ' dB')})"
                if c.lower_gain_margin > 0.0
                else ""
            )
            lines.append(
                f"  channel {i}: GM = {f(c.gain_margin_db, ' dB')} at {f(c.phase_crossover)} "
                f"rad/s{both}, PM = {f(c.phase_margin, ' deg')} at {f(c.gain_crossover)} "
                f"rad/s, delay margin {f(c.delay_margin, ' s')} "
                f"({f(c.delay_margin_samples)} samples), disk margin {f(c.disk_margin)}"
            )
        return "\n".join(lines)

    def bode(self, path: Any = None) -> Any:
        """Bode figure of each channel's loop and sigma_max of S and T.

        Parameters
        ----------
        path : str or Path or None, optional
            Also save the figure there, atomically (the format by the suffix, default
            PNG); None: only return it.

        Returns
        -------
        matplotlib.figure.Figure
            Magnitude (dB) and phase (deg) of each ``L_i`` and the largest singular
            values of S and T against frequency (rad/s), up to the Nyquist frequency.
        """
        from rpfc.analysis.robustness_plots import bode_figure

        return bode_figure(self, path)

    def nyquist(self, path: Any = None) -> Any:
        """Nyquist figure of each channel's loop with the -1 point and the unit circle.

        Parameters
        ----------
        path : str or Path or None, optional
            Also save the figure there, atomically (the format by the suffix, default
            PNG); None: only return it.

        Returns
        -------
        matplotlib.figure.Figure
            Each ``L_i`` in the complex plane, zoomed to ``|L| <= 4``.
        """
        from rpfc.analysis.robustness_plots import nyquist_figure

        return nyquist_figure(self, path)


def _response(L: LoopTransfer, w: FloatArray) -> tuple[ComplexArray, NDArray[np.bool_]]:
    """``L`` at each frequency (the ends at the real z = 1, -1) and where it is finite
    (False at a pole on the unit circle, e.g. an integrator's z = 1)."""
    nyq = np.pi / L.dt
    out = np.zeros((w.size, L.m, L.m), dtype=np.complex128)
    ok = np.ones(w.size, dtype=bool)
    n = L.A.shape[0]
    inner = (w > 0.0) & (w < nyq)
    if inner.any():
        out[inner] = L.response(w[inner])  # no pole strictly inside (0, pi / dt) is expected
        ok[inner] = np.all(np.isfinite(out[inner]), axis=(1, 2))
    for k in np.flatnonzero(~inner):
        M = (1.0 if w[k] == 0.0 else -1.0) * np.eye(n) - L.A
        if np.linalg.cond(M) > 1e14:
            ok[k] = False
            continue
        out[k] = L.C @ np.linalg.solve(M, L.B)
    return out, ok


def _sensitivity(M: ComplexArray) -> ComplexArray:
    """``M^-1`` per frequency; inf where ``I + L`` is singular (a closed-loop eigenvalue on
    the unit circle: a loop that is not STABLE, whose margins are not shown)."""
    try:
        return np.asarray(np.linalg.inv(M), dtype=np.complex128)
    except np.linalg.LinAlgError:
        out = np.empty_like(M)
        for k in range(M.shape[0]):
            try:
                out[k] = np.linalg.inv(M[k])
            except np.linalg.LinAlgError:
                out[k] = np.inf
        return out


def _sigma_max(L: LoopTransfer, v: float, which: str) -> float:
    Lw, ok = _response(L, np.array([v]))
    if not ok[0]:
        return 0.0 if which == "S" else 1.0
    S = _sensitivity(np.eye(L.m)[None] + Lw)[0]
    M = S if which == "S" else np.eye(L.m) - S
    return float(np.linalg.norm(M, 2))


def _refined_max(fun: Any, w: FloatArray, vals: FloatArray) -> tuple[float, float]:
    k = int(np.argmax(vals))
    best, at = float(vals[k]), float(w[k])
    lo, hi = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
    if hi > lo:
        res = scipy.optimize.minimize_scalar(
            lambda v: -fun(v), bounds=(lo, hi), method="bounded",
            options={"xatol": 1e-13 * max(hi, 1.0)},
        )  # fmt: skip
        if -float(res.fun) > best:
            best, at = -float(res.fun), float(res.x)
    return best, at


def robustness(
    controller: object,
    plant: DiscreteModel | None = None,
    *,
    omega: ArrayLikeFloat = None,
    tolerance: float = MARGINAL_TOLERANCE,
) -> RobustnessReport:
    """Margins of a controller's loop on ``plant`` (default the design model).

    Parameters
    ----------
    controller : PFC, RPFC or their design
    plant : DiscreteModel, optional
        The true plant the loop is closed on (same n, m, dt): a plant other than the
        design model gives the margins under that mismatch.
    omega : array_like, optional
        Frequencies, rad/s, in ``(0, pi / dt]`` (default :func:`default_omega`); 0,
        pi / dt and points near the loop's poles are added. Crossovers are refined
        between grid points (Brent), the peaks Ms, Mt, the stability margin and the disk
        margins around their worst grid point.
    tolerance : float, optional
        The MARGINAL band of the verdict (:func:`~rpfc.control.augmented.stability_verdict`).

    Returns
    -------
    RobustnessReport

    Examples
    --------
    >>> from rpfc import DiscreteModel, PFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> rep = robustness(PFC(m, (80, 90, 150), 0.2))
    >>> rep.verdict, round(rep.channels[0].phase_margin, 2) > 30, rep.Ms >= 1.0
    ('STABLE', True, True)
    """
    L = loop_transfer(controller, plant)
    w = default_omega(L.dt) if omega is None else np.asarray(omega, dtype=np.float64).ravel()
    if w.size < 2 or not np.all(np.isfinite(w)) or np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise DesignError("omega must be at least 2 increasing positive frequencies (rad/s)")
    if w[-1] > np.pi / L.dt * (1 + 1e-12):
        raise DesignError(f"omega must not exceed the Nyquist frequency pi / dt = {np.pi / L.dt:g}")
    w = np.minimum(w, np.pi / L.dt)
    rho = float(np.max(np.abs(np.linalg.eigvals(L.A - L.B @ L.C))))
    verdict = stability_verdict(rho, tolerance)
    channels = tuple(siso_margins(L.channel(i), w) for i in range(L.m))
    grid = frequency_grid(L.A, L.dt, w)
    Lw, ok = _response(L, grid)
    eye = np.eye(L.m)
    with np.errstate(all="ignore"):  # at (rounding away from) a pole of L: S = 0 there
        ok &= np.all(np.isfinite(Lw), axis=(1, 2))
        ok[ok] &= np.linalg.cond(eye[None] + Lw[ok]) < 1e14
    grid, Lw = grid[ok], Lw[ok]
    S = _sensitivity(eye[None] + Lw)
    sv_S = np.linalg.norm(S, 2, axis=(1, 2))
    sv_T = np.linalg.norm(eye[None] - S, 2, axis=(1, 2))
    Ms, _ = _refined_max(lambda v: _sigma_max(L, v, "S"), grid, sv_S)
    Mt, _ = _refined_max(lambda v: _sigma_max(L, v, "T"), grid, sv_T)
    if L.m == 1:
        alpha, wdm = channels[0].disk_margin, channels[0].disk_frequency
    else:
        peak, k = _peak_mu(S - 0.5 * eye[None])
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]

        def mu_at(v: float) -> float:
            Lv, fine = _response(L, np.array([v]))
            if not fine[0]:
                return 0.5
            return _mu_upper(_sensitivity((eye + Lv[0])[None])[0] - 0.5 * eye)

        wdm = float(grid[k])
        if hi > lo:
            res = scipy.optimize.minimize_scalar(
                lambda v: -mu_at(v), bounds=(lo, hi), method="bounded",
                options={"xatol": 1e-12 * max(hi, 1.0)},
            )  # fmt: skip
            if -float(res.fun) > peak:
                peak, wdm = -float(res.fun), float(res.x)
        alpha = float("inf") if peak == 0.0 else 1.0 / peak
    dgm, dpm = disk_margin_from_alpha(alpha)
    return RobustnessReport(
        loop=L,
        omega=w,
        channels=channels,
        Ms=Ms,
        Mt=Mt,
        disk_margin=alpha,
        disk_gain_margin=dgm,
        disk_phase_margin=dpm,
        verdict=verdict,
        spectral_radius=rho,
        disk_frequency=wdm,
    )
