"""Vehicle parameters (paper Table 1): the ``[vehicle]`` declaration, with units."""

from __future__ import annotations

import math
from dataclasses import asdict, fields
from typing import Annotated, Any

import numpy as np
import pydantic
from numpy.typing import NDArray
from pydantic_core import ArgsKwargs

from rpfc.errors import ScenarioError
from rpfc.fields import Number, OneOf, PositiveVec3, declared, key, replaced
from rpfc.quadrotor.cf_vehicles import VEHICLES, CrazyflieVehicle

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
    "VECTOR_SIZE",
    "VECTOR_SLOTS",
    "QuadrotorParams",
    "factor_row",
    "factor_vector",
    "hover_squared",
    "preset_values",
    "valid_vectors",
]

# Indices into the packed parameter vector used by the pure (and compiled) dynamics.
P_M, P_L, P_JXX, P_JYY, P_JZZ, P_CL, P_CD, P_TAU, P_G = range(9)
VECTOR_SIZE = 9
#: Where each key of a paper vehicle sits in :meth:`QuadrotorParams.as_vector`.
VECTOR_SLOTS: dict[str, tuple[int, ...]] = {
    "mass": (P_M,),
    "arm_length": (P_L,),
    "inertia": (P_JXX, P_JYY, P_JZZ),
    "lift_coefficient": (P_CL,),
    "drag_coefficient": (P_CD,),
    "rotor_time_constant": (P_TAU,),
    "gravity": (P_G,),
}


@declared("vehicle", ScenarioError)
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
    preset : str or None
        A Crazyflie 2.x preset (:data:`~rpfc.quadrotor.cf_vehicles.VEHICLES`): the flight
        engines then fly its plant (:mod:`rpfc.quadrotor.cf_plant`: "x" frame, quadratic
        rotor curves, linear drag, its rotor dynamics and speed limits) and the keys above
        are the preset's (:func:`preset_values`); giving one of them with another value is
        an error naming it.

    Examples
    --------
    >>> p = QuadrotorParams()
    >>> round(p.hover_speed, 2)
    495.14
    """

    mass: Number = key("M, the vehicle's mass", "kg", default=0.5, gt=0, allow_inf_nan=False)
    arm_length: Number = key(
        "L, rotor axis to centre of mass", "m", default=0.2, gt=0, allow_inf_nan=False
    )
    inertia: PositiveVec3 = key(
        "(Jxx, Jyy, Jzz), the diagonal inertia tensor", "kg m^2", default=(0.008, 0.009, 0.015)
    )
    lift_coefficient: Number = key(
        "C_L: thrust per rotor = C_L Omega^2", "N s^2", default=5.0e-6, gt=0, allow_inf_nan=False
    )
    drag_coefficient: Number = key(
        "C_D: counter-torque per rotor = C_D Omega^2",
        "N m s^2",
        default=5.0e-7,
        gt=0,
        allow_inf_nan=False,
    )
    rotor_time_constant: Number = key(
        "T_Omega, the first-order rotor lag (eq. 69)", "s", default=0.02, gt=0, allow_inf_nan=False
    )
    gravity: Number = key("g", "m/s^2", default=9.80665, gt=0, allow_inf_nan=False)
    preset: Annotated[str, OneOf(tuple(VEHICLES))] | None = key(
        "a Crazyflie 2.x preset: its plant is flown, the other [vehicle] keys are its values",
        default=None,
    )

    @pydantic.model_validator(mode="before")
    @classmethod
    def _from_preset(cls, values: Any) -> Any:
        """With ``preset``, the other keys are the preset's (a key given with another
        value is refused, naming it)."""
        given = (values.kwargs or {}) if isinstance(values, ArgsKwargs) else values
        name = given.get("preset") if isinstance(given, dict) else None
        if not isinstance(name, str) or name not in VEHICLES:
            return values  # no preset, or a bad one (the field's check names it)
        filled = preset_values(VEHICLES[name])
        for k, v in filled.items():
            if k in given and given[k] != v and (k != "inertia" or tuple(given[k]) != v):
                raise ValueError(
                    f"{k}: set by preset {name!r} ({v!r}); leave it out or give that value"
                )
        out = {**given, **filled}
        return ArgsKwargs((), out) if isinstance(values, ArgsKwargs) else out

    @pydantic.model_validator(mode="after")
    def _finite_hover(self) -> Any:
        """The hover rotor speed squared, M g / (4 C_L), must be a finite number: else
        the first sample is already non-finite (on both engines alike)."""
        squared = hover_squared(self.mass, self.gravity, self.lift_coefficient)
        if not math.isfinite(squared):  # the key named: the factor furthest from 1
            factors = {
                "mass": abs(self.mass),
                "gravity": abs(self.gravity),
                "lift_coefficient": 1.0 / abs(self.lift_coefficient),
            }
            key = max(factors, key=lambda k: abs(math.log(factors[k])))
            size = "small" if key == "lift_coefficient" else "large"
            raise ValueError(
                f"{key}: the hover rotor speed squared mass * gravity / (4 lift_coefficient) "
                f"= {squared} is not a finite number; {key} ({getattr(self, key)}) is too {size}"
            )
        return self

    @classmethod
    def paper(cls) -> QuadrotorParams:
        """The paper's Table 1 vehicle."""
        return cls()

    @property
    def hover_speed(self) -> float:
        """Rotor speed that balances gravity, ``sqrt(M g / (4 C_L))``, rad/s."""
        return math.sqrt(hover_squared(self.mass, self.gravity, self.lift_coefficient))

    def as_vector(self) -> NDArray[np.float64]:
        """Pack into the float vector the pure dynamics take (indices ``P_*``).

        Returns
        -------
        ndarray, shape (9,)
            M (kg), l (m), J_xx, J_yy, J_zz (kg m^2), C_L (N s^2), C_D (N m s^2),
            T_Omega (s), g (m/s^2).
        """
        v = np.empty(VECTOR_SIZE)
        for name, slots in VECTOR_SLOTS.items():
            v[list(slots)] = getattr(self, name)
        return v

    @property
    def crazyflie(self) -> CrazyflieVehicle | None:
        """The Crazyflie preset's vehicle, or None (the paper plant)."""
        return None if self.preset is None else VEHICLES[self.preset]

    def scaled(self, **factors: float) -> QuadrotorParams:
        """A copy with fields multiplied by factors (e.g. ``mass=1.2``), for mismatch studies.

        Parameters
        ----------
        **factors : float
            Field name -> dimensionless factor (``inertia`` scales all three moments).

        Returns
        -------
        QuadrotorParams
            The scaled, validated copy.
        """
        if self.preset is not None:
            raise ScenarioError(
                f"vehicle.preset {self.preset!r}: its plant is scaled by "
                "rpfc.quadrotor.cf_vehicles.scaled_vehicle (mismatch), not as a paper vehicle"
            )
        changes = {}
        for name, f in factors.items():
            if name not in _field_names(self):
                raise ScenarioError(f"unknown vehicle parameter {name!r}")
            value = getattr(self, name)
            changes[name] = tuple(v * f for v in value) if name == "inertia" else value * f
        return replaced(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary (TOML/JSON ready).

        Returns
        -------
        dict
            Field name -> value (``inertia`` as a list), in the units of the fields.
        """
        d = asdict(self)
        d["inertia"] = list(d["inertia"])
        if d["preset"] is None:  # an omitted key
            del d["preset"]
        return d


def preset_values(vehicle: CrazyflieVehicle) -> dict[str, Any]:
    """The ``[vehicle]`` keys of a Crazyflie preset: its mass, moment arm (the x and y
    distance of a rotor axis, what the moments use), inertia, gravity and first-order
    rotor time constant; ``lift_coefficient`` and ``drag_coefficient`` are the hover
    secants of its thrust and torque polynomials (``f(O_h) / O_h^2``, ``tau(O_h) / O_h^2``),
    so :attr:`QuadrotorParams.hover_speed` is the preset's.

    Examples
    --------
    >>> v = VEHICLES["cf21B_500"]
    >>> p = QuadrotorParams(preset="cf21B_500")
    >>> p.mass, p.inertia, round(p.hover_speed / v.hover_speed, 12)
    (0.04338, (2.5e-05, 2.8e-05, 4.9e-05), 1.0)
    """
    o = vehicle.hover_speed
    rpm = 2.0 * math.pi / 60.0
    m0, m1, m2 = vehicle.rpm_to_torque
    n = o / rpm
    return {
        "mass": vehicle.mass,
        "arm_length": vehicle.moment_arm,
        "inertia": vehicle.inertia,
        "lift_coefficient": vehicle.rotor_thrust(o) / (o * o),
        "drag_coefficient": (m0 + m1 * n + m2 * n * n) / (o * o),
        "rotor_time_constant": vehicle.rotor_time_constant,
        "gravity": vehicle.gravity,
    }


def hover_squared(mass: Any, gravity: Any, lift_coefficient: Any) -> Any:
    """The hover rotor speed squared, ``M g / (4 C_L)``, (rad/s)^2, of one vehicle
    (floats) or of many (arrays): the one formula of :attr:`QuadrotorParams.hover_speed`,
    its check and the packed hover states.

    Parameters
    ----------
    mass, gravity, lift_coefficient : float or ndarray
        M (kg), g (m/s^2), C_L (N s^2).

    Returns
    -------
    float or ndarray

    Examples
    --------
    >>> round(hover_squared(0.5, 9.80665, 5e-6), 1)
    245166.2
    """
    return mass * gravity / (4.0 * lift_coefficient)


def factor_vector(**factors: float) -> NDArray[np.float64]:
    """The factors of :meth:`QuadrotorParams.scaled` in :meth:`~QuadrotorParams.as_vector`'s
    layout: ``v.as_vector() * factor_vector(**f)`` is ``v.scaled(**f).as_vector()``, bit for
    bit (the same products).

    Parameters
    ----------
    **factors : float
        Vehicle key -> dimensionless factor (``inertia`` scales all three moments).

    Returns
    -------
    ndarray, shape (9,)
        The factors in the slots of :data:`VECTOR_SLOTS`, 1 elsewhere.

    Raises
    ------
    ScenarioError
        Naming an unknown key.

    Examples
    --------
    >>> v = QuadrotorParams()
    >>> bool((v.as_vector() * factor_vector(mass=1.2, inertia=0.9)
    ...       == v.scaled(mass=1.2, inertia=0.9).as_vector()).all())
    True
    """
    return np.array(factor_row(**factors), dtype=np.float64)


def factor_row(**factors: float) -> list[float]:
    """:func:`factor_vector` as a list of floats (its keys, slots and error), so that many
    runs' rows become one array at once.

    Examples
    --------
    >>> factor_row(mass=1.2)[:2]
    [1.2, 1.0]
    """
    out = [1.0] * VECTOR_SIZE
    for name, f in factors.items():
        slots = VECTOR_SLOTS.get(name)
        if slots is None:
            raise ScenarioError(f"unknown vehicle parameter {name!r}")
        for i in slots:
            out[i] = f
    return out


def valid_vectors(vectors: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which rows of ``vectors`` (:meth:`~QuadrotorParams.as_vector` layout, shape (n, 9))
    a paper vehicle's declaration accepts: every key positive and finite, and a finite
    hover speed squared (:meth:`QuadrotorParams._finite_hover`). A row it refuses is built
    as a :class:`QuadrotorParams` to get the error that names its key.

    Parameters
    ----------
    vectors : ndarray, shape (n, 9)
        Vehicle vectors, one per row.

    Returns
    -------
    ndarray of bool, shape (n,)
        True where the declaration accepts the row.

    Examples
    --------
    >>> v = QuadrotorParams().as_vector()
    >>> valid_vectors(np.stack([v, v * 0.0, v * 1e300])).tolist()
    [True, False, False]
    """
    with np.errstate(over="ignore", invalid="ignore"):
        hover2 = hover_squared(vectors[:, P_M], vectors[:, P_G], vectors[:, P_CL])
    return (np.isfinite(vectors) & (vectors > 0.0)).all(axis=1) & np.isfinite(hover2)


def _field_names(obj: Any) -> tuple[str, ...]:
    """The field names of a dataclass instance (those of QuadrotorParams computed once)."""
    if type(obj) is QuadrotorParams:
        return _PARAM_FIELDS
    return tuple(f.name for f in fields(obj))


_PARAM_FIELDS = tuple(f.name for f in fields(QuadrotorParams))
