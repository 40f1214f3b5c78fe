"""Classical and disk margins of a discrete SISO loop on the whole unit circle.

A discrete loop ``L(z)`` can lose stability anywhere on ``|z| = 1``, including the two
real points ``z = 1`` (omega = 0) and ``z = -1`` (the Nyquist frequency pi / dt), where
``L`` is real: a loop whose ``L(-1)`` is negative has a phase crossover there, and
scaling the loop by ``1 / |L(-1)|`` puts a closed-loop eigenvalue on ``z = -1``.

Here, on ``omega`` in ``[0, pi / dt]``:

* phase crossovers: the roots of ``Im L(e^{j omega dt})`` with ``Re L < 0``, found by
  Brent's method between the points of a grid where ``Im L`` changes sign, at the grid's
  local minima of ``|Im L|`` (a double root) and at both ends, evaluated at the real
  ``z = 1`` and ``z = -1``; gain margins ``k = 1 / |L|`` there;
* gain crossovers ``|L| = 1`` likewise; phase margins ``angle(L) mod 360 - 180``;
* the delay margin: the smallest extra delay ``tau`` with ``omega_c tau = PM`` (mod
  2 pi) over the gain crossovers, in s and in samples (``tau / dt``, fractional; the
  classical definition, as MATLAB's ``allmargin``). A fractional delay is not a rational
  discrete system, and where ``|L(-1)| >= 1`` a whole sample of delay can destabilise the
  loop before ``tau``; so the whole samples the loop tolerates are also counted exactly,
  from the eigenvalues of the loop with ``d = 1, 2, ...`` delay states
  (``delay_samples_tolerated``, up to :data:`DELAY_SCAN_LIMIT`);
* the stability margin ``min |1 + L|`` and the balanced disk margin
  ``alpha = 1 / max |1 / (1 + L) - 1/2|`` (skew 0), refined around their worst grid point.

The grid is the user's (or :func:`default_omega`) together with points around the angle
of every loop pole near the unit circle (a lightly damped resonance is narrower than a
log grid's spacing) and both ends.

These margins describe a loop that is stable as it stands: scaling a stable loop by its
upper gain margin is the first gain (above 1) that makes it marginal.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

if TYPE_CHECKING:
    from rpfc.analysis.transfer import LoopTransfer

__all__ = [
    "DELAY_SCAN_LIMIT",
    "ChannelMargins",
    "default_omega",
    "delayed_loop",
    "disk_margin_from_alpha",
    "frequency_grid",
    "siso_margins",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: Whole samples of extra delay checked by eigenvalues for ``delay_samples_tolerated``.
DELAY_SCAN_LIMIT = 50


def default_omega(dt: float, points: int = 4000) -> FloatArray:
    """Log-spaced grid from ``1e-6 pi / dt`` to ``pi / dt`` (the Nyquist frequency), rad/s."""
    nyq = np.pi / dt
    return np.logspace(np.log10(nyq * 1e-6), np.log10(nyq), points)


def frequency_grid(A: FloatArray, dt: float, omega: FloatArray) -> FloatArray:
    """``omega`` (rad/s, in ``(0, pi / dt]``) with 0, ``pi / dt`` and points around the
    angle of each eigenvalue of ``A`` within 0.5 of the unit circle (spaced by fractions of
    its distance ``1 - |p|`` to the circle), sorted and unique.

    Examples
    --------
    >>> w = frequency_grid(np.array([[0.5]]), 0.1, np.array([1.0, 2.0]))
    >>> float(w[0]), float(w[-1]) == np.pi / 0.1
    (0.0, True)
    """
    nyq = np.pi / dt
    extra = [np.array([0.0, nyq])]
    for p in np.linalg.eigvals(A) if A.size else []:
        r = abs(p)
        if r < 0.5 or r > 1.5:
            continue
        centre = abs(float(np.angle(p))) / dt
        width = max(abs(1.0 - r), 1e-9) / dt
        offsets = width * np.array([-10, -3, -1, -0.3, -0.1, 0.0, 0.1, 0.3, 1, 3, 10])
        extra.append(centre + offsets)
    w = np.concatenate([np.asarray(omega, dtype=np.float64), *extra])
    w = w[(w >= 0.0) & (w <= nyq)]
    return np.unique(w)


def disk_margin_from_alpha(alpha: float, skew: float = 0.0) -> tuple[float, float]:
    """Disk-based gain margin (dB) and phase margin (deg) of a disk margin ``alpha``.

    The formulas of ``control.disk_margins``: the disk's real-axis intercepts
    ``gamma_min = (1 - alpha (1 - skew) / 2) / (1 + alpha (1 + skew) / 2)`` and
    ``gamma_max = (1 + alpha (1 - skew) / 2) / (1 - alpha (1 + skew) / 2)``, phase margin
    ``arccos((1 + gamma_min gamma_max) / (gamma_min + gamma_max))``. Where rounding puts
    that cosine at or above 1 (``alpha`` near 0: a disk shrunk to the point 1) the phase
    margin is 0 deg (python-control reports inf there).

    Examples
    --------
    >>> [round(v, 4) for v in disk_margin_from_alpha(0.5)]
    [4.437, 28.0725]
    >>> disk_margin_from_alpha(1e-16)
    (0.0, 0.0)
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        gmin = (1 - 0.5 * alpha * (1 - skew)) / (1 + 0.5 * alpha * (1 + skew))
        gmax = (1 + 0.5 * alpha * (1 - skew)) / (1 - 0.5 * alpha * (1 + skew))
        dgm = float(20 * np.log10(np.minimum(1 / gmin, gmax)))
    if np.isnan(dgm):
        dgm = float("inf")
    if np.isinf(gmax):
        return dgm, 90.0
    c = float((1 + gmin * gmax) / (gmin + gmax))
    if c >= 1.0:
        return max(dgm, 0.0), 0.0
    return dgm, float("inf") if c <= -1.0 else float(np.degrees(np.arccos(c)))


@dataclass(frozen=True)
class ChannelMargins:
    """Margins of one SISO loop (one plant-input channel, the other channels closed).

    Attributes
    ----------
    gain_margin : float
        Factor: of the upper and lower gain margins, the one nearest 1 in log
        (``control.stability_margins``' choice); ``inf``: no phase crossover.
        ``gain_margin_db`` in dB.
    phase_margin : float
        Degrees, the smallest in magnitude over the gain crossovers (``inf``: none).
    stability_margin : float
        Smallest ``|1 + L_i|`` on the unit circle (dimensionless).
    phase_crossover, gain_crossover : float or None
        Frequencies of the gain and phase margins, rad/s (``pi / dt``: at z = -1).
    disk_margin : float
        Balanced disk margin alpha of the channel.
    disk_gain_margin, disk_phase_margin : float
        dB and degrees.
    phase_crossovers, gain_margins : tuple of float
        Every phase crossover on ``[0, pi / dt]`` (rad/s) and its gain margin (factor).
    gain_crossovers, phase_margins : tuple of float
        Every gain crossover (rad/s) and its phase margin (deg).
    upper_gain_margin : float
        Smallest factor above 1 that puts a closed-loop eigenvalue on the unit circle
        (``inf``: none).
    lower_gain_margin : float
        Largest factor below 1 that does (0: none; an open-loop unstable loop has one).
    delay_margin : float
        Smallest extra loop delay that makes the loop marginal, s (``inf``: no gain
        crossover); ``delay_margin_samples`` is the same in samples (fractional).
    dt : float
        Sampling time, s.
    disk_frequency, stability_margin_frequency : float or None
        Where the disk margin and the stability margin are reached, rad/s.
    delay_samples_tolerated : int
        Largest ``d`` such that the loop with 0, 1, ..., d whole samples of extra delay at
        the plant input is stable (eigenvalues; at most :data:`DELAY_SCAN_LIMIT`, which
        then means "at least"; -1 for a loop that is not stable).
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
    upper_gain_margin: float = float("inf")
    lower_gain_margin: float = 0.0
    delay_margin: float = float("inf")
    dt: float = 1.0
    disk_frequency: float | None = None
    stability_margin_frequency: float | None = None
    delay_samples_tolerated: int = -1

    @property
    def gain_margin_db(self) -> float:
        """Gain margin in dB."""
        return _db(self.gain_margin)

    @property
    def upper_gain_margin_db(self) -> float:
        """Upper gain margin in dB (``inf``: none)."""
        return _db(self.upper_gain_margin)

    @property
    def lower_gain_margin_db(self) -> float:
        """Lower gain margin in dB (``-inf``: none)."""
        return _db(self.lower_gain_margin)

    @property
    def delay_margin_samples(self) -> float:
        """Delay margin in samples (``delay_margin / dt``)."""
        return self.delay_margin / self.dt


def _db(k: float) -> float:
    return float(20 * np.log10(k)) if k > 0 else -np.inf


def _at(L: LoopTransfer, z: complex) -> complex:
    """``L(z)`` of a SISO loop; inf at a pole."""
    n = L.A.shape[0]
    M = z * np.eye(n) - L.A
    try:
        with np.errstate(all="ignore"):
            x = np.linalg.solve(M, L.B[:, 0])
    except np.linalg.LinAlgError:
        return complex(np.inf)
    if np.linalg.cond(M) > 1e14:
        return complex(np.inf)
    return complex(L.C[0] @ x)


def _circle(L: LoopTransfer, w: FloatArray) -> ComplexArray:
    """``L`` at each frequency of ``w``; the ends 0 and pi / dt at the real z = 1, -1."""
    nyq = np.pi / L.dt
    out = np.empty(w.size, dtype=np.complex128)
    inner = (w > 0.0) & (w < nyq)
    if inner.any():
        out[inner] = L.response(w[inner])[:, 0, 0]
    for k in np.flatnonzero(~inner):
        v = _at(L, 1.0 if w[k] == 0.0 else -1.0)
        out[k] = complex(v.real, 0.0) if np.isfinite(v) else complex(np.inf)
    return out


def _roots(fun: Callable[[float], float], w: FloatArray, vals: FloatArray) -> list[float]:
    """Roots of ``fun`` on the grid: exact zeros, sign changes (Brent) and double roots
    (a local minimum of ``|fun|`` between two grid points that reaches 0)."""
    ok = np.isfinite(vals)
    out = [float(w[k]) for k in np.flatnonzero(vals == 0.0)]
    s = np.sign(vals)
    for k in np.flatnonzero((s[:-1] * s[1:] < 0) & ok[:-1] & ok[1:]):
        out.append(float(scipy.optimize.brentq(fun, w[k], w[k + 1], xtol=1e-14, rtol=1e-15)))
    a = np.abs(vals)
    for i in range(1, w.size - 1):
        if not (ok[i - 1] and ok[i] and ok[i + 1]) or s[i - 1] * s[i + 1] <= 0 or s[i] == 0:
            continue
        if a[i] <= a[i - 1] and a[i] <= a[i + 1] and s[i] == s[i - 1]:
            res = scipy.optimize.minimize_scalar(
                lambda v: abs(fun(v)), bounds=(w[i - 1], w[i + 1]), method="bounded",
                options={"xatol": 1e-14 * w[i + 1]},
            )  # fmt: skip
            if abs(float(res.fun)) <= 1e-12 * max(1.0, a[i - 1], a[i + 1]):
                out.append(float(res.x))
    return sorted(set(out))


def _extreme(fun: Callable[[float], float], w: FloatArray, vals: FloatArray) -> tuple[float, float]:
    """Minimum of ``fun`` and where: the grid's smallest ``vals`` refined between its
    neighbours (Brent's bounded method)."""
    k = int(np.nanargmin(vals))
    best, at = float(vals[k]), float(w[k])
    lo, hi = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
    if hi > lo:
        res = scipy.optimize.minimize_scalar(
            fun, bounds=(lo, hi), method="bounded", options={"xatol": 1e-13 * max(hi, 1.0)}
        )
        if float(res.fun) < best:
            best, at = float(res.fun), float(res.x)
    return best, at


def delayed_loop(L: LoopTransfer, d: int) -> FloatArray:
    """Closed-loop matrix of ``L`` with ``d`` whole samples of delay at the plant input:
    ``s+ = A s + B q_d``, ``q_1+ = -C s``, ``q_(j+1)+ = q_j``.

    Examples
    --------
    >>> from rpfc.analysis.transfer import LoopTransfer
    >>> one = np.eye(1)
    >>> delayed_loop(LoopTransfer(0.5 * one, one, 0.2 * one, 1.0), 1).tolist()
    [[0.5, 1.0], [-0.2, 0.0]]
    """
    n = L.A.shape[0]
    if d == 0:
        return L.A - L.B @ L.C
    M = np.zeros((n + d, n + d))
    M[:n, :n] = L.A
    M[:n, n + d - 1] = L.B[:, 0]
    M[n, :n] = -L.C[0]
    for j in range(1, d):
        M[n + j, n + j - 1] = 1.0
    return M


def _tolerated(L: LoopTransfer, limit: int) -> int:
    for d in range(limit + 1):
        if float(np.max(np.abs(np.linalg.eigvals(delayed_loop(L, d))))) >= 1.0:
            return d - 1
    return limit


def siso_margins(L: LoopTransfer, omega: FloatArray) -> ChannelMargins:
    """Margins of a SISO loop on the unit circle (module docstring), ``omega`` in rad/s."""
    dt = L.dt
    w = frequency_grid(L.A, dt, omega)
    Lw = _circle(L, w)

    def resp(v: float) -> complex:
        return complex(_circle(L, np.array([v]))[0])

    fin = np.isfinite(Lw)
    imag = np.where(fin, Lw.imag, np.nan)
    w180 = tuple(
        v
        for v in _roots(lambda v: resp(v).imag, w, imag)
        if np.isfinite(resp(v)) and resp(v).real < 0.0
        and abs(resp(v).imag) <= 1e-9 * abs(resp(v))
    )  # fmt: skip
    gms = np.array([1.0 / abs(resp(v)) for v in w180])
    mag = np.where(fin, np.abs(Lw) - 1.0, np.nan)
    wc = tuple(_roots(lambda v: abs(resp(v)) - 1.0, w, mag))
    pms = np.array([np.remainder(np.degrees(np.angle(resp(v))), 360.0) - 180.0 for v in wc])
    up = gms[gms > 1.0]
    lowg = gms[gms < 1.0]
    upper = float(up.min()) if up.size else float("inf")
    lower = float(lowg.max()) if lowg.size else 0.0
    if gms.size:
        k = int(np.argmin(np.abs(np.log(gms))))
        gm, wpc = float(gms[k]), w180[k]
    else:
        gm, wpc = float("inf"), None
    if pms.size:
        k = int(np.argmin(np.abs(pms)))
        pm, wgc = float(pms[k]), wc[k]
    else:
        pm, wgc = float("inf"), None
    delays = [
        np.remainder(np.radians(p), 2 * np.pi) / v for p, v in zip(pms, wc, strict=True) if v > 0
    ]
    delay = float(min(delays)) if delays else float("inf")

    def dist(v: float) -> float:
        r = resp(v)
        return abs(1.0 + r) if np.isfinite(r) else np.inf

    sm, wsm = _extreme(dist, w, np.where(fin, np.abs(1.0 + Lw), np.inf))

    def neg_disk(v: float) -> float:
        r = resp(v)
        return -abs(1.0 / (1.0 + r) - 0.5) if np.isfinite(r) else -0.5

    with np.errstate(divide="ignore", invalid="ignore"):
        dvals = np.where(fin, -np.abs(1.0 / (1.0 + Lw) - 0.5), -0.5)
    peak, wdm = _extreme(neg_disk, w, dvals)
    dm = float("inf") if peak == 0.0 else 1.0 / -peak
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
        upper_gain_margin=upper,
        lower_gain_margin=lower,
        delay_margin=delay,
        dt=dt,
        disk_frequency=wdm,
        stability_margin_frequency=wsm,
        delay_samples_tolerated=_tolerated(
            L,
            int(
                min(
                    DELAY_SCAN_LIMIT,
                    np.ceil(delay / dt) + 1 if np.isfinite(delay) else DELAY_SCAN_LIMIT,
                )
            ),
        ),
    )
