"""Wind: steady wind, Dryden turbulence and discrete gusts, as an inertial-frame force.

Turbulence model: the Dryden form of MIL-F-8785C (§3.7.2.2, continuous shaping filters)
at low altitude (h < 1000 ft), the same as MIL-HDBK-1797:

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
    H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2
    H_w(s) = sigma_w sqrt(L_w / (pi V)) (1 + sqrt(3) (L_w / V) s) / (1 + (L_w / V) s)^2

driven by unit-intensity white noise, so that the one-sided PSDs in omega (rad/s) are

    Phi_u(w) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u w / V)^2)
    Phi_v(w) = sigma_v^2 (L_v / (pi V)) (1 + 3 (L_v w / V)^2) / (1 + (L_v w / V)^2)^2

with h in feet: L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4, and the
intensities W20 = 15 / 30 / 45 kt for light / moderate / severe. Axes: u along the mean
wind (north if there is none), v to its right, w down (NED). The filters are discretised
exactly (zero-order hold of the state-space form, white noise of variance 1/dt per
sample), and seeded through an explicit ``numpy.random.Generator``.

Discrete gusts use the "1 - cosine" shape of MIL-F-8785C §3.7.3:
``v(t) = A/2 (1 - cos(2 pi (t - t0) / T))`` for ``t0 <= t <= t0 + T``.

The wind enters the dynamics as an aerodynamic force in the inertial frame,
``F = k_w v_wind`` (linear drag of a vehicle at rest relative to the ground; the drag of
the vehicle's own velocity is not modelled), with ``k_w`` = ``drag`` in N s/m.
"""

from __future__ import annotations

import math
from typing import Annotated, Self

import numpy as np
import pydantic
from numpy.typing import NDArray

from rpfc.budget import check_turbulence
from rpfc.errors import ScenarioError
from rpfc.fields import Integer, Number, OneOf, Vec3, declared, key
from rpfc.sim.kinds import TURBULENCE_KINDS

__all__ = ["Gust", "WindSpec", "dryden_parameters", "dryden_psd", "dryden_velocity"]

FloatArray = NDArray[np.float64]
FT = 0.3048  # m per ft
KT = 0.514444  # m/s per knot
INTENSITY_W20 = {"light": 15.0 * KT, "moderate": 30.0 * KT, "severe": 45.0 * KT}


def dryden_parameters(altitude: float, w20: float) -> tuple[FloatArray, FloatArray]:
    """Scale lengths (m) and intensities (m/s) of the u, v, w components (low altitude).

    Examples
    --------
    >>> L, s = dryden_parameters(10.0, 15 * 0.514444)
    >>> [round(float(v), 2) for v in L]
    [67.37, 67.37, 10.0]
    """
    h_ft = max(altitude / FT, 10.0)  # the low-altitude forms are defined down to ~10 ft
    Lw = h_ft
    Lu = h_ft / (0.177 + 0.000823 * h_ft) ** 1.2
    sw = 0.1 * w20
    su = sw / (0.177 + 0.000823 * h_ft) ** 0.4
    return np.array([Lu, Lu, Lw]) * FT, np.array([su, su, sw])


def dryden_psd(omega: FloatArray, L: float, sigma: float, V: float, axis: str) -> FloatArray:
    """One-sided Dryden PSD ``Phi(omega)`` in (m/s)^2 / (rad/s) (``axis`` "u" or "v"/"w").

    Examples
    --------
    >>> float(dryden_psd(np.array([0.0]), 10.0, 1.0, 5.0, "u")[0]) == 2 * 10 / (np.pi * 5)
    True
    """
    a = L * np.asarray(omega, dtype=float) / V
    if axis == "u":
        return np.asarray(sigma**2 * (2 * L / (np.pi * V)) / (1 + a * a))
    return np.asarray(sigma**2 * (L / (np.pi * V)) * (1 + 3 * a * a) / (1 + a * a) ** 2)


def _filter_ss(L: float, sigma: float, V: float, axis: str) -> tuple[FloatArray, ...]:
    tau = L / V
    if axis == "u":
        k = sigma * math.sqrt(2 * L / (math.pi * V))
        return (np.array([[-1 / tau]]), np.array([[1.0]]), np.array([[k / tau]]), np.array([[0.0]]))
    k = sigma * math.sqrt(L / (math.pi * V))
    # k (1 + sqrt3 tau s) / (1 + tau s)^2 in controllable canonical form
    a1, a0 = 2 / tau, 1 / tau**2
    b1, b0 = k * math.sqrt(3) / tau, k / tau**2
    return (
        np.array([[0.0, 1.0], [-a0, -a1]]),
        np.array([[0.0], [1.0]]),
        np.array([[b0, b1]]),
        np.array([[0.0]]),
    )


def dryden_velocity(
    t_count: int, dt: float, altitude: float, w20: float, airspeed: float, rng: np.random.Generator
) -> FloatArray:
    """Turbulence velocities (m/s) along (u, v, w) at ``t_count`` samples.

    Unit white noise (one-sided PSD 1 in omega, i.e. variance ``pi / dt`` per sample,
    held over each step) drives the exactly discretised (ZOH) filters; the filters run
    through a warm-up of ten of their time constants first so that the record starts
    stationary.

    Examples
    --------
    >>> v = dryden_velocity(1000, 0.01, 10.0, 7.7, 5.0, np.random.default_rng(0))
    >>> v.shape
    (1000, 3)
    """
    import scipy.linalg
    import scipy.signal

    if airspeed <= 0:
        raise ValueError("airspeed must be positive")
    L, s = dryden_parameters(altitude, w20)
    warm_up = 10 * float(L.max()) / airspeed / dt  # ten filter time constants, samples
    check_turbulence(warm_up + t_count)
    warm = math.ceil(warm_up)
    noise = rng.standard_normal((warm + t_count, 3)) * math.sqrt(math.pi / dt)
    out = np.zeros((t_count, 3))
    for i, axis in enumerate(("u", "v", "w")):
        A, B, C, _ = _filter_ss(float(L[i]), float(s[i]), airspeed, axis)
        n = A.shape[0]
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A * dt
        M[:n, n:] = B * dt
        E = scipy.linalg.expm(M) if np.all(np.isfinite(M)) else M
        if not np.all(np.isfinite(E)):
            raise ScenarioError(
                f"wind.airspeed ({airspeed} m/s) gives a Dryden filter that overflows at "
                f"dt = {dt} s (scale length {float(L[i]):.3g} m); use a moderate airspeed"
            )
        Ad, Bd = E[:n, :n], E[:n, n:]
        num, den = scipy.signal.ss2tf(Ad, Bd, C, np.zeros((1, 1)))
        y = scipy.signal.lfilter(num[0], den, noise[:, i])
        out[:, i] = y[warm:]
    return out


@declared("gust", ScenarioError)
class Gust:
    """A "1 - cosine" discrete gust: start (s), length (s), amplitude (3, m/s, NED).

    Examples
    --------
    Zero before and at the start, the full amplitude halfway, zero again at the end:

    >>> g = Gust(start=1.0, length=2.0, amplitude=(4.0, 0.0, -1.0))
    >>> v = g(np.array([0.0, 1.0, 1.5, 2.0, 3.0]))
    >>> v.shape, v[:, 0].round(6).tolist()
    ((5, 3), [0.0, 0.0, 2.0, 4.0, 0.0])
    """

    start: Number = key(meaning="gust start time", units="s", allow_inf_nan=False)
    length: Number = key(meaning="gust length", units="s", gt=0, allow_inf_nan=False)
    amplitude: Vec3 = key(meaning="peak wind velocity, NED", units="m/s")

    def __call__(self, t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        phase = (t - self.start) / self.length
        on = ((phase >= 0) & (phase <= 1)).astype(float)
        shape = 0.5 * (1 - np.cos(2 * np.pi * np.clip(phase, 0, 1))) * on
        return shape[:, None] * np.asarray(self.amplitude, dtype=float)[None, :]


@declared("wind", ScenarioError)
class WindSpec:
    """Wind for a flight (all optional; default no wind).

    Attributes
    ----------
    steady : tuple of 3 float
        Mean wind, m/s, inertial NED.
    turbulence : str
        "none", "light", "moderate" or "severe" (W20 = 15, 30, 45 kt), or "custom".
    w20 : float
        Wind speed at 20 ft, m/s, for "custom".
    altitude : float
        Altitude for the Dryden scales, m.
    airspeed : float
        V of the Dryden filters, m/s (the vehicle's speed relative to the air; for a
        hovering vehicle use the mean wind speed; default 5 m/s).
    gusts : tuple of Gust
    drag : float
        k_w, N s/m: force = k_w v_wind (inertial frame).
    seed : int
        Seed of the turbulence Generator.

    Examples
    --------
    >>> w = WindSpec(steady=(2.0, 0.0, 0.0), drag=0.1)
    >>> w.active, w.force(np.zeros(2), 0.01).tolist(), WindSpec().active
    (True, [[0.2, 0.0, 0.0], [0.2, 0.0, 0.0]], False)
    >>> t = np.arange(200) * 0.01
    >>> light = WindSpec(turbulence="light", seed=1)
    >>> v = light.velocity(t, 0.01)
    >>> v.shape, bool(np.array_equal(v, light.velocity(t, 0.01)))
    ((200, 3), True)
    """

    steady: Vec3 = key("mean wind, inertial NED", "m/s", default=(0.0, 0.0, 0.0))
    turbulence: Annotated[str, OneOf(TURBULENCE_KINDS)] = key(
        "Dryden turbulence: light, moderate, severe (W20 = 15, 30, 45 kt) or custom", default="none"
    )
    w20: Number = key(
        "wind speed at 20 ft for turbulence = custom", "m/s", default=0.0, allow_inf_nan=False
    )
    altitude: Number = key(
        "altitude of the Dryden scale lengths", "m", default=10.0, allow_inf_nan=False
    )
    airspeed: Number = key(
        "V of the Dryden filters (speed relative to the air)",
        "m/s",
        default=5.0,
        allow_inf_nan=False,
    )
    gusts: tuple[Gust, ...] = key(
        "1 - cosine discrete gusts: [{start, length, amplitude}, ...]", factory=tuple
    )
    drag: Number = key(
        "k_w: wind force = k_w v_wind, inertial frame", "N s/m", default=0.1, allow_inf_nan=False
    )
    seed: Integer = key("seed of the turbulence generator", default=0, ge=0)

    @pydantic.model_validator(mode="after")
    def _turbulence_needs(self) -> Self:
        if self.turbulence != "none" and self.airspeed <= 0:
            raise ValueError("airspeed must be positive for turbulence")
        if self.turbulence == "custom" and self.w20 <= 0:
            raise ValueError("w20 must be positive for turbulence = 'custom'")
        return self

    @property
    def active(self) -> bool:
        """True if there is any wind."""
        return any(self.steady) or self.turbulence != "none" or bool(self.gusts)

    def check_budget(self, samples: int, dt: float) -> None:
        """Refuse turbulence whose warm-up and flight samples exceed the memory budget."""
        if self.turbulence != "none":
            w20 = self.w20 if self.turbulence == "custom" else INTENSITY_W20[self.turbulence]
            L, _ = dryden_parameters(self.altitude, w20)
            check_turbulence(10 * float(L.max()) / self.airspeed / dt + samples)

    def velocity(self, t: FloatArray, dt: float) -> FloatArray:
        """Wind velocity (K, 3), m/s, NED, at the sample times ``t``."""
        t = np.asarray(t, dtype=float)
        v = np.tile(np.asarray(self.steady, dtype=float), (t.size, 1))
        if self.turbulence != "none":
            w20 = self.w20 if self.turbulence == "custom" else INTENSITY_W20[self.turbulence]
            uvw = dryden_velocity(
                t.size, dt, self.altitude, w20, self.airspeed, np.random.default_rng(self.seed)
            )
            heading = math.atan2(self.steady[1], self.steady[0]) if any(self.steady[:2]) else 0.0
            c, s = math.cos(heading), math.sin(heading)
            v[:, 0] += c * uvw[:, 0] - s * uvw[:, 1]
            v[:, 1] += s * uvw[:, 0] + c * uvw[:, 1]
            v[:, 2] += uvw[:, 2]
        for g in self.gusts:
            v += g(t)
        return v

    def force(self, t: FloatArray, dt: float) -> FloatArray:
        """Aerodynamic force (K, 3), N, inertial frame."""
        v = self.velocity(t, dt)
        with np.errstate(over="ignore"):  # an overflow makes the flight non_finite
            return self.drag * v
