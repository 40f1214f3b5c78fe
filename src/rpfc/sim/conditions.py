"""Flight conditions beyond the paper: actuators, sensors, failure limits (and wind, in
:mod:`rpfc.sim.wind`), as frozen dataclasses with units, parsed from scenario tables.

    [actuators]  omega_min (rad/s, 0), omega_max (rad/s, inf), delay (s, 0)
    [sensors]    position_noise (m), velocity_noise (m/s), attitude_noise (rad),
                 rate_noise (rad/s) — standard deviations of white noise on the state fed
                 to the controllers; seed
    [limits]     tilt (deg, 60), tilt_time (s, 0.3), position (m, 1000),
                 attitude_singular (deg, 85)
    [wind]       steady (3, m/s), turbulence ("none" | "light" | "moderate" | "severe" |
                 "custom"), w20 (m/s), altitude (m), airspeed (m/s), drag (N s/m), seed,
                 gusts = [{start, length, amplitude}, ...]

The declarations (pydantic dataclasses) validate both the file tables and Python
construction; see ``docs/files.md`` for every key.
"""

from __future__ import annotations

import math
from typing import Self

import numpy as np
import pydantic
from numpy.typing import NDArray

from rpfc.budget import check_delay
from rpfc.errors import ScenarioError
from rpfc.fields import Integer, Number, declared, key

__all__ = ["ActuatorSpec", "LimitsSpec", "SensorSpec"]


@declared("actuators", ScenarioError)
class ActuatorSpec:
    """Rotor limits and delay of the simulated plant (the controller does not know them).

    Attributes
    ----------
    omega_min, omega_max : float
        Rotor speed limits, rad/s: the plant saturates the command to this range.
    delay : float
        Actuator delay, s (a whole number of dt): the command computed at step k acts
        from step k + delay/dt.

    Examples
    --------
    >>> a = ActuatorSpec(omega_max=800.0, delay=0.02)
    >>> a.active, a.delay_steps(0.01), ActuatorSpec().active
    (True, 2, False)
    >>> ActuatorSpec(delay=0.015).delay_steps(0.01)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: actuators.delay (0.015 s) must be a multiple of dt (0.01 s)
    >>> ActuatorSpec(omega_min=900.0, omega_max=800.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: actuators.omega_min (900.0) must be below omega_max (800.0)
    """

    omega_min: Number = key(
        "lowest rotor speed the plant allows", "rad/s", default=0.0, ge=0, allow_inf_nan=False
    )
    omega_max: Number = key(
        "highest rotor speed the plant allows (inf: none)", "rad/s", default=math.inf, gt=0
    )
    delay: Number = key(
        "actuator delay, a whole number of dt", "s", default=0.0, ge=0, allow_inf_nan=False
    )

    @pydantic.model_validator(mode="after")
    def _ordered(self) -> Self:
        if not self.omega_min < self.omega_max:
            raise ValueError(
                f"omega_min ({self.omega_min}) must be below omega_max ({self.omega_max})"
            )
        return self

    def delay_steps(self, dt: float) -> int:
        """The delay in samples (raises if it is not a whole number of dt)."""
        steps = self.delay / dt
        check_delay(steps)
        if abs(steps - round(steps)) > 1e-6:
            raise ScenarioError(
                f"actuators.delay ({self.delay} s) must be a multiple of dt ({dt} s)"
            )
        return round(steps)

    @property
    def active(self) -> bool:
        """True if the plant saturates or delays."""
        return self.omega_min > 0 or math.isfinite(self.omega_max) or self.delay > 0


@declared("sensors", ScenarioError)
class SensorSpec:
    """Measurement noise on the state fed to the controllers (standard deviations).

    Examples
    --------
    Only the noisy states get noise, reproducibly from the seed:

    >>> s = SensorSpec(position_noise=0.01, seed=3)
    >>> n = s.noise(5)
    >>> s.active, n.shape, bool(np.all(n[:, 3:] == 0)), bool(np.all(n[:, :3] != 0))
    (True, (5, 16), True, True)
    >>> bool(np.array_equal(n, s.noise(5))), SensorSpec().active
    (True, False)
    """

    position_noise: Number = key(
        "standard deviation of the position noise", "m", default=0.0, ge=0, allow_inf_nan=False
    )
    velocity_noise: Number = key(
        "standard deviation of the velocity noise", "m/s", default=0.0, ge=0, allow_inf_nan=False
    )
    attitude_noise: Number = key(
        "standard deviation of the attitude noise", "rad", default=0.0, ge=0, allow_inf_nan=False
    )
    rate_noise: Number = key(
        "standard deviation of the body-rate noise", "rad/s", default=0.0, ge=0, allow_inf_nan=False
    )
    seed: Integer = key("seed of the noise generator", default=0, ge=0)

    @property
    def active(self) -> bool:
        """True if any noise is set."""
        return any(
            v > 0
            for v in (
                self.position_noise,
                self.velocity_noise,
                self.attitude_noise,
                self.rate_noise,
            )
        )

    def noise(self, samples: int) -> NDArray[np.float64]:
        """Noise added to the 16-state (K, 16); rotor speeds are not measured (zero)."""
        rng = np.random.default_rng(self.seed)
        std = np.zeros(16)
        std[0:3], std[3:6] = self.position_noise, self.velocity_noise
        std[6:9], std[9:12] = self.attitude_noise, self.rate_noise
        return rng.standard_normal((samples, 16)) * std[None, :]


@declared("limits", ScenarioError)
class LimitsSpec:
    """Failure detection.

    Attributes
    ----------
    tilt : float
        |roll| or |pitch| beyond this (deg) for ``tilt_time`` stops the flight with
        status "tilt_exceeded" (as PX4's failure detector: 60 deg, 0.3 s).
    tilt_time : float
        s.
    position : float
        |zeta| beyond this (m) stops the flight: "position_diverged".
    attitude_singular : float
        |Theta| at which R_r is about to be singular (deg): "attitude_singular".
    max_tilt : float or None
        The cascade's tilt limit (deg; PX4's MPC_TILTMAX_AIR is 45). Set, it also caps
        the thrust and makes the mixer keep thrust and roll/pitch before yaw
        (:mod:`rpfc.quadrotor.limits`); None: off (the paper).
    thrust_min, thrust_max : float
        With ``max_tilt``, the thrust the cascade commands stays within these shares of
        the rotors' full thrust (PX4's MPC_THR_MIN = 0.12 and MPC_THR_MAX); below 1 the
        rest is kept for attitude.

    Examples
    --------
    >>> [round(float(v), 4) for v in LimitsSpec().vector(0.01)]  # rad, samples, m, rad
    [1.0472, 30.0, 1000.0, 1.4835]
    >>> LimitsSpec(attitude_singular=95.0)
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: limits.attitude_singular must be below 90.0 (deg), got 95.0
    """

    tilt: Number = key(
        "|roll| or |pitch| beyond this for tilt_time stops the flight (tilt_exceeded)",
        "deg",
        default=60.0,
        gt=0,
    )
    tilt_time: Number = key(
        "how long the tilt may exceed the limit", "s", default=0.3, gt=0, allow_inf_nan=False
    )
    position: Number = key(
        "|zeta| beyond this stops the flight (position_diverged)", "m", default=1000.0, gt=0
    )
    attitude_singular: Number = key(
        "|Theta| at which R_r is about to be singular (attitude_singular)",
        "deg",
        default=85.0,
        gt=0,
        lt=90,
    )
    max_tilt: Number | None = key(
        "the cascade's tilt limit; also caps the thrust and prioritises the mixer "
        "(omitted: off, the paper)",
        "deg",
        default=None,
        gt=0,
        lt=90,
    )
    thrust_min: Number = key(
        "least thrust the cascade commands, share of the rotors' full thrust (with max_tilt)",
        "1",
        default=0.12,
        ge=0,
        lt=1,
    )
    thrust_max: Number = key(
        "thrust cap of the cascade, share of the rotors' full thrust (with max_tilt)",
        "1",
        default=0.75,
        gt=0,
        le=1,
    )

    def vector(self, dt: float) -> NDArray[np.float64]:
        """[tilt (rad), tilt samples, position (m), attitude_singular (rad)]."""
        return np.array(
            [
                math.radians(self.tilt),
                max(1, math.ceil(self.tilt_time / dt - 1e-9)),
                self.position,
                math.radians(self.attitude_singular),
            ]
        )
