"""Vehicle parameters (paper Table 1) as a frozen dataclass with units."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpfc.errors import ScenarioError

__all__ = [
    "P_CD",
    "P_CL",
    "P_G",
    "P_JXX",
    "P_JYY",
    "P_JZZ",
    "P_L",
    "P_M",
    "P_TAU",
    "QuadrotorParams",
]

# Indices into the packed parameter vector used by the pure (and compiled) dynamics.
P_M, P_L, P_JXX, P_JYY, P_JZZ, P_CL, P_CD, P_TAU, P_G = range(9)


@dataclass(frozen=True)
class QuadrotorParams:
    """Quadrotor parameters; the defaults are the paper's Table 1.

    Attributes
    ----------
    mass : float
        M, kg.
    arm_length : float
        L, m (rotor axis to centre of mass).
    inertia : tuple of 3 float
        (Jxx, Jyy, Jzz), kg m^2 (diagonal inertia tensor).
    lift_coefficient : float
        C_L, N s^2 (thrust per rotor = C_L Omega^2).
    drag_coefficient : float
        C_D, N m s^2 (counter-torque per rotor = C_D Omega^2).
    rotor_time_constant : float
        T_Omega, s (first-order rotor lag, eq. 69).
    gravity : float
        g, m/s^2.

    Examples
    --------
    >>> p = QuadrotorParams()
    >>> round(p.hover_speed, 2)
    495.14
    """

    mass: float = 0.5
    arm_length: float = 0.2
    inertia: tuple[float, float, float] = field(default=(0.008, 0.009, 0.015))
    lift_coefficient: float = 5.0e-6
    drag_coefficient: float = 5.0e-7
    rotor_time_constant: float = 0.02
    gravity: float = 9.80665

    def __post_init__(self) -> None:
        try:
            inertia = tuple(float(v) for v in self.inertia)
        except (TypeError, ValueError) as exc:
            raise ScenarioError(
                f"vehicle.inertia must be 3 numbers (kg m^2), got {self.inertia!r}"
            ) from exc
        if len(inertia) != 3:
            raise ScenarioError(f"vehicle.inertia must be 3 numbers (kg m^2), got {self.inertia!r}")
        object.__setattr__(self, "inertia", inertia)
        for name in ("mass", "arm_length", "lift_coefficient", "drag_coefficient",
                     "rotor_time_constant", "gravity"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ScenarioError(f"vehicle.{name} must be a number, got {value!r}")
            if not math.isfinite(value) or value <= 0:
                raise ScenarioError(f"vehicle.{name} must be positive and finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if any(not math.isfinite(v) or v <= 0 for v in inertia):
            raise ScenarioError(f"vehicle.inertia entries must be positive, got {inertia!r}")

    @classmethod
    def paper(cls) -> QuadrotorParams:
        """The paper's Table 1 vehicle."""
        return cls()

    @property
    def hover_speed(self) -> float:
        """Rotor speed that balances gravity, ``sqrt(M g / (4 C_L))``, rad/s."""
        return math.sqrt(self.mass * self.gravity / (4.0 * self.lift_coefficient))

    def as_vector(self) -> NDArray[np.float64]:
        """Pack into the float vector the pure dynamics take (indices ``P_*``)."""
        jxx, jyy, jzz = self.inertia
        return np.array(
            [self.mass, self.arm_length, jxx, jyy, jzz, self.lift_coefficient,
             self.drag_coefficient, self.rotor_time_constant, self.gravity],
            dtype=np.float64,
        )

    def scaled(self, **factors: float) -> QuadrotorParams:
        """A copy with fields multiplied by factors (e.g. ``mass=1.2``), for mismatch studies."""
        values = asdict(self)
        for key, f in factors.items():
            if key not in values:
                raise ScenarioError(f"unknown vehicle parameter {key!r}")
            if key == "inertia":
                values[key] = tuple(v * f for v in values[key])
            else:
                values[key] = values[key] * f
        return QuadrotorParams(**values)

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary (TOML/JSON ready)."""
        d = asdict(self)
        d["inertia"] = list(d["inertia"])
        return d
