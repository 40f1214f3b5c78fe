"""Robustness of the linear loop, broken at the plant input (eqs. 50-53 opened at u).

With the plant input ``v`` cut from the controller's output ``u`` (``yc = 0``), the
open loop on ``s = [x; z]`` (``x`` for PFC) is

    s(k+1) = Ao s + Bo v,   u = Ko s,      Ao = [Ap, 0; S (A - I) + S B Kx, I],  Bo = [Bp; 0]
                                           Ko = [Kx + Ksigma S, -Ksigma]

and the loop transfer, in python-control's negative-feedback convention, is
``L(z) = -Ko (z I - Ao)^-1 Bo`` (m x m); closing ``v = u`` gives back the closed loop.

* Per channel ``i`` (loop-at-a-time, the other channels closed): the SISO loop ``L_i``,
  its gain margin, phase margin, stability margin, as ``control.stability_margins``
  defines them, and its disk margin.
* The whole loop: ``S = (I + L)^-1``, ``T = I - S``; ``Ms = max sigma_max(S)``,
  ``Mt = max sigma_max(T)``; and the multiloop disk margin (balanced, skew 0): the
  smallest ``alpha = 1 / mu(S - I/2)`` over frequency, mu for one complex scalar per
  input channel, as ``control.disk_margins`` computes it (whose MIMO case needs slycot;
  here the D-scaled upper bound ``min_D sigma_max(D M D^-1)`` is minimised directly, a
  convex problem in ``log D``; for two or three channels it is mu itself).

Frequencies are in rad/s, on ``(0, pi / dt]``; margins in dB and degrees.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

from rpfc.analysis.loop import check_plant, design_of
from rpfc.control.rpfc import RPFCDesign
from rpfc.errors import DesignError
from rpfc.linear import DiscreteModel

__all__ = [
    "ChannelMargins",
    "LoopTransfer",
    "RobustnessReport",
    "disk_margin_from_alpha",
    "loop_transfer",
    "robustness",
]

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
        """``L(e^{j omega dt})`` at each frequency (rad/s), shape (len(omega), m, m)."""
        w = np.atleast_1d(np.asarray(omega, dtype=np.float64))
        z = np.exp(1j * w * self.dt)
        n = self.A.shape[0]
        M = z[:, None, None] * np.eye(n)[None] - self.A[None]
        X = np.linalg.solve(M, np.broadcast_to(self.B, (w.size, *self.B.shape)))
        return np.einsum("ij,wjk->wik", self.C, X)

    def channel(self, i: int) -> LoopTransfer:
        """The SISO loop of channel ``i`` with every other channel closed."""
        others = [j for j in range(self.m) if j != i]
        # closing v_j = u_j = -(C s)_j for j != i
        A = self.A - self.B[:, others] @ self.C[others, :]
        return LoopTransfer(A, self.B[:, [i]], self.C[[i], :], self.dt)

    def to_statespace(self) -> Any:
        """As a discrete ``control.StateSpace`` (needs python-control)."""
        import control

        return control.ss(self.A, self.B, self.C, np.zeros((self.m, self.m)), self.dt)


def loop_transfer(controller: object, plant: DiscreteModel | None = None) -> LoopTransfer:
    """The loop transfer ``L`` of a controller on ``plant``, broken at the plant input.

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


def disk_margin_from_alpha(alpha: float, skew: float = 0.0) -> tuple[float, float]:
    """Disk-based gain margin (dB) and phase margin (deg) of a disk margin ``alpha``.

    The formulas of ``control.disk_margins``: the disk's real-axis intercepts
    ``gamma_min = (1 - alpha (1 - skew) / 2) / (1 + alpha (1 + skew) / 2)`` and
    ``gamma_max = (1 + alpha (1 - skew) / 2) / (1 - alpha (1 + skew) / 2)``.

    Examples
    --------
    >>> [round(v, 4) for v in disk_margin_from_alpha(0.5)]
    [4.4370, 28.0725]
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        gmin = (1 - 0.5 * alpha * (1 - skew)) / (1 + 0.5 * alpha * (1 + skew))
        gmax = (1 + 0.5 * alpha * (1 - skew)) / (1 - 0.5 * alpha * (1 + skew))
        dgm = float(20 * np.log10(np.minimum(1 / gmin, gmax)))
    if np.isnan(dgm):
        dgm = float("inf")
    if np.isinf(gmax):
        return dgm, 90.0
    c = (1 + gmin * gmax) / (gmin + gmax)
    return dgm, float("inf") if abs(c) >= 1.0 else float(np.degrees(np.arccos(c)))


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


def _peak_mu(M: NDArray[np.complexfloating[Any, Any]]) -> float:
    """``max_k mu(M[k])`` over the grid; the D-scaled bound at each frequency is at most
    ``sigma_max(M[k])``, so frequencies are visited by decreasing sigma_max and the search
    stops when that bound falls below the best value found (the same maximum, sooner)."""
    upper = np.linalg.norm(M, 2, axis=(1, 2))
    best = 0.0
    for k in np.argsort(-upper, kind="stable"):
        if upper[k] <= best:
            break
        best = max(best, _mu_upper(M[k]))
    return best


@dataclass(frozen=True)
class ChannelMargins:
    """Loop-at-a-time margins of one plant-input channel (the other channels closed).

    Attributes
    ----------
    gain_margin : float
        Factor (``inf``: no phase crossover); ``gain_margin_db`` in dB.
    phase_margin : float
        Degrees (``inf``: no gain crossover).
    stability_margin : float
        Smallest ``|1 + L_i|`` (dimensionless).
    phase_crossover, gain_crossover : float or None
        Frequencies of the gain and phase margins, rad/s.
    disk_margin : float
        Balanced disk margin alpha of the channel.
    disk_gain_margin, disk_phase_margin : float
        dB and degrees.
    phase_crossovers, gain_margins : tuple of float
        Every phase crossover on the grid (rad/s) and its gain margin (factor).
    gain_crossovers, phase_margins : tuple of float
        Every gain crossover on the grid (rad/s) and its phase margin (deg).
    """

    gain_margin: float
    phase_margin: float
    stability_margin: float
    phase_crossover: float | None
    gain_crossover: float | None
    disk_margin: float
    disk_gain_margin: float
    disk_phase_margin: float
    phase_crossovers: tuple[float, ...] = ()
    gain_margins: tuple[float, ...] = ()
    gain_crossovers: tuple[float, ...] = ()
    phase_margins: tuple[float, ...] = ()

    @property
    def gain_margin_db(self) -> float:
        """Gain margin in dB."""
        return float(20 * np.log10(self.gain_margin)) if self.gain_margin > 0 else -np.inf


@dataclass(frozen=True, eq=False)
class RobustnessReport:
    """Result of :func:`robustness`.

    Attributes
    ----------
    loop : LoopTransfer
    omega : ndarray
        The frequency grid, rad/s.
    channels : tuple of ChannelMargins
    Ms, Mt : float
        Peaks of ``sigma_max(S)`` and ``sigma_max(T)`` (dimensionless).
    disk_margin, disk_gain_margin, disk_phase_margin : float
        Multiloop (all channels at once) balanced disk margin, dB, degrees.
    """

    loop: LoopTransfer
    omega: FloatArray
    channels: tuple[ChannelMargins, ...]
    Ms: float
    Mt: float
    disk_margin: float
    disk_gain_margin: float
    disk_phase_margin: float

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (``None`` for an infinite margin)."""

        def num(v: float | None) -> float | None:
            return None if v is None or not np.isfinite(v) else float(v)

        return {
            "Ms": num(self.Ms),
            "Mt": num(self.Mt),
            "disk_margin": num(self.disk_margin),
            "disk_gain_margin_db": num(self.disk_gain_margin),
            "disk_phase_margin_deg": num(self.disk_phase_margin),
            "channels": [
                {
                    "gain_margin_db": num(c.gain_margin_db),
                    "phase_margin_deg": num(c.phase_margin),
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
            return "inf" if v is None or not np.isfinite(v) else f"{v:.4g}{unit}"

        lines = [
            "Robustness (loop broken at the plant input):",
            f"  Ms = {f(self.Ms)}, Mt = {f(self.Mt)}; multiloop disk margin alpha = "
            f"{f(self.disk_margin)} ({f(self.disk_gain_margin, ' dB')}, "
            f"{f(self.disk_phase_margin, ' deg')})",
        ]
        for i, c in enumerate(self.channels):
            lines.append(
                f"  channel {i}: GM = {f(c.gain_margin_db, ' dB')} at {f(c.phase_crossover)} "
                f"rad/s, PM = {f(c.phase_margin, ' deg')} at {f(c.gain_crossover)} rad/s, "
                f"disk margin {f(c.disk_margin)}"
            )
        return "\n".join(lines)

    def bode(self, path: Any = None) -> Any:
        """Bode figure of each channel's loop and sigma_max of S and T (:mod:`.plots`)."""
        from rpfc.analysis.robustness_plots import bode_figure

        return bode_figure(self, path)

    def nyquist(self, path: Any = None) -> Any:
        """Nyquist figure of each channel's loop with the -1 point and the unit circle."""
        from rpfc.analysis.robustness_plots import nyquist_figure

        return nyquist_figure(self, path)


def default_omega(dt: float, points: int = 4000) -> FloatArray:
    """Log-spaced grid from ``1e-6 pi / dt`` to ``pi / dt`` (the Nyquist frequency), rad/s."""
    nyq = np.pi / dt
    return np.logspace(np.log10(nyq * 1e-6), np.log10(nyq), points)


def _crossings(fun: Any, w: FloatArray, vals: FloatArray) -> list[float]:
    """Roots of ``fun`` between grid points where ``vals = fun(w)`` changes sign."""
    out = [float(w[k]) for k in np.flatnonzero(vals == 0.0)]
    for k in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
        out.append(float(scipy.optimize.brentq(fun, w[k], w[k + 1], xtol=1e-14, rtol=1e-15)))
    return sorted(out)


def _siso_margins(L: LoopTransfer, w: FloatArray) -> ChannelMargins:
    """Margins of a SISO loop on the grid, with the conventions of control.stability_margins."""

    def resp(v: float) -> complex:
        if v == 0.0:
            dc = _dc_gain(L)
            return complex(np.inf if dc is None else dc)
        return complex(L.response([v])[0, 0, 0])

    # Below the Nyquist frequency only: control.stability_margins keeps angles in [0, pi).
    w = w[w < np.pi / L.dt * (1 - 1e-12)]
    Lw = L.response(w)[:, 0, 0]
    # phase crossovers: Im L = 0 with Re L <= 0; GM = 1 / |L| there
    w180 = tuple(v for v in _crossings(lambda v: resp(v).imag, w, Lw.imag) if resp(v).real <= 0)
    dc = _dc_gain(L)
    if dc is not None and dc <= 0.0:  # control.stability_margins counts omega = 0 too
        w180 = (0.0, *w180)
    gms = np.array([1.0 / abs(resp(v)) if resp(v) != 0 else np.inf for v in w180])
    # gain crossovers: |L| = 1; PM = angle(L) mod 360 - 180
    wc = tuple(_crossings(lambda v: abs(resp(v)) - 1.0, w, np.abs(Lw) - 1.0))
    pms = np.array([np.remainder(np.degrees(np.angle(resp(v))), 360.0) - 180.0 for v in wc])
    if gms.size and not np.all(np.isinf(gms)):
        k = int(np.argmin(np.abs(np.log(gms))))
        gm, wpc = float(gms[k]), w180[k]
    else:
        gm, wpc = float("inf"), None
    if pms.size:
        k = int(np.argmin(np.abs(pms)))
        pm, wgc = float(pms[k]), wc[k]
    else:
        pm, wgc = float("inf"), None
    sm = _refined_min(lambda v: abs(1.0 + resp(v)), w, np.abs(1.0 + Lw))
    dm = 1.0 / float(np.max(np.abs(1.0 / (1.0 + Lw) - 0.5)))  # balanced disk (skew 0)
    dgm, dpm = disk_margin_from_alpha(dm)
    return ChannelMargins(
        gain_margin=gm,
        phase_margin=pm,
        stability_margin=sm,
        phase_crossover=wpc,
        gain_crossover=wgc,
        disk_margin=dm,
        disk_gain_margin=dgm,
        disk_phase_margin=dpm,
        phase_crossovers=w180,
        gain_margins=tuple(float(g) for g in gms),
        gain_crossovers=wc,
        phase_margins=tuple(float(v) for v in pms),
    )


def _dc_gain(L: LoopTransfer) -> float | None:
    """``L(1)`` of a SISO loop, or None when it has a pole at z = 1 (an integrator)."""
    M = np.eye(L.A.shape[0]) - L.A
    if np.linalg.cond(M) > 1e12:
        return None
    return float((L.C @ np.linalg.solve(M, L.B))[0, 0])


def _refined_min(fun: Any, w: FloatArray, vals: FloatArray) -> float:
    """Minimum of ``fun``: the grid's smallest ``vals`` refined between its neighbours."""
    k = int(np.argmin(vals))
    lo, hi = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
    if hi <= lo:
        return float(vals[k])
    res = scipy.optimize.minimize_scalar(
        fun, bounds=(lo, hi), method="bounded", options={"xatol": 1e-13 * hi}
    )
    return float(min(res.fun, vals[k]))


def _sigma_max(L: LoopTransfer, v: float, which: str) -> float:
    Lw = L.response([v])[0]
    S = np.linalg.inv(np.eye(L.m) + Lw)
    M = S if which == "S" else np.eye(L.m) - S
    return float(np.linalg.norm(M, 2))


def robustness(
    controller: object,
    plant: DiscreteModel | None = None,
    *,
    omega: ArrayLikeFloat = None,
) -> RobustnessReport:
    """Margins of a controller's loop on ``plant`` (default the design model).

    Parameters
    ----------
    controller : PFC, RPFC or their design
    plant : DiscreteModel, optional
        The plant the loop is closed on (same n, m, dt).
    omega : array_like, optional
        Frequencies, rad/s, in ``(0, pi / dt]`` (default :func:`default_omega`). The
        disk margins are the worst case over this grid (as ``control.disk_margins``);
        crossovers are refined between grid points, the peaks Ms, Mt and the
        stability margin around the worst grid point.

    Returns
    -------
    RobustnessReport

    Examples
    --------
    >>> from rpfc import DiscreteModel, PFC
    >>> m = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    >>> rep = robustness(PFC(m, (80, 90, 150), 0.2))
    >>> round(rep.channels[0].phase_margin, 2) > 30, rep.Ms >= 1.0
    (True, True)
    """
    L = loop_transfer(controller, plant)
    w = default_omega(L.dt) if omega is None else np.asarray(omega, dtype=np.float64).ravel()
    if w.size < 2 or not np.all(np.isfinite(w)) or np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise DesignError("omega must be at least 2 increasing positive frequencies (rad/s)")
    if w[-1] > np.pi / L.dt * (1 + 1e-12):
        raise DesignError(f"omega must not exceed the Nyquist frequency pi / dt = {np.pi / L.dt:g}")
    channels = tuple(_siso_margins(L.channel(i), w) for i in range(L.m))
    Lw = L.response(w)
    S = np.linalg.inv(np.eye(L.m)[None] + Lw)
    sv_S = np.linalg.norm(S, 2, axis=(1, 2))
    sv_T = np.linalg.norm(np.eye(L.m)[None] - S, 2, axis=(1, 2))
    Ms = -_refined_min(lambda v: -_sigma_max(L, v, "S"), w, -sv_S)
    Mt = -_refined_min(lambda v: -_sigma_max(L, v, "T"), w, -sv_T)
    alpha = 1.0 / _peak_mu(S - 0.5 * np.eye(L.m)[None])
    dgm, dpm = disk_margin_from_alpha(alpha)
    return RobustnessReport(
        loop=L,
        omega=w,
        channels=tuple(channels),
        Ms=Ms,
        Mt=Mt,
        disk_margin=alpha,
        disk_gain_margin=dgm,
        disk_phase_margin=dpm,
    )
