"""Presets of the four Crazyflie 2.x variants, identified from real flights.

Source of every number: the MIT-licensed package ``drone-models`` 0.1.0, file
``drone_models/data/params.toml`` (one table per variant), by M. Rath and M. Schuck.
The numbers are restated here, so the presets need no optional dependency;
``tests/unit/test_crazyflie_vehicles.py`` checks them against the installed package.

Frames of the identified quantities (those of ``drone-models`` and of the firmware): body
forward-left-up (FLU), world z up. Rotors numbered as the firmware's motors, top view::

        M4 (front left)    M1 (front right)
                      \\  /
                       \\/        x_body forward (up the page), y_body left
                       /\\
                      /  \\
        M3 (rear left)     M2 (rear right)

The :attr:`CrazyflieVehicle.mixing_matrix` rows are the signs of each motor's roll, pitch
and yaw moment in that body frame: ``tau_x = l * row0 . f``, ``tau_y = l * row1 . f``,
``tau_z = row2 . tau_p``, with ``f`` the rotor thrusts, ``tau_p`` the rotor drag torques and
``l`` the :attr:`~CrazyflieVehicle.moment_arm`. rpfc's own state convention (NED, FRD, Euler
angles) is converted for the firmware in :mod:`rpfc.crazyflie.conventions`; the plant in rpfc's
convention is :mod:`rpfc.quadrotor.cf_plant`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from rpfc.errors import ScenarioError

__all__ = [
    "DRONE_MODELS_VERSION",
    "RPM",
    "VEHICLES",
    "CrazyflieVehicle",
    "scaled_vehicle",
    "vehicle",
]

#: Version of ``drone-models`` whose ``data/params.toml`` the presets restate.
DRONE_MODELS_VERSION = "0.1.0"
#: One revolution per minute in rad/s.
RPM = 2.0 * math.pi / 60.0

_MIXING = ((-1.0, -1.0, 1.0, 1.0), (-1.0, 1.0, 1.0, -1.0), (-1.0, 1.0, -1.0, 1.0))

Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]


@dataclass(frozen=True)
class CrazyflieVehicle:
    """One Crazyflie 2.x variant (units per field; source in :attr:`source`).

    Attributes
    ----------
    name : str
        The variant's name in ``drone-models``.
    mass : float
        kg.
    moment_arm : float
        m: the x and y distance of each rotor axis from the centre of mass (``L`` of
        ``drone-models``; the rotor's distance from the centre is ``sqrt(2)`` times it).
    inertia : (3,) float
        (Jxx, Jyy, Jzz), kg m^2, diagonal inertia tensor (the same in FLU and FRD).
    gravity : float
        m/s^2 (``drone-models`` uses 9.81).
    rpm_to_thrust : (3,) float
        (k0, k1, k2): thrust per rotor ``k0 + k1 n + k2 n^2``, N, with ``n`` in RPM
        (units N, N/RPM, N/RPM^2).
    rpm_to_torque : (3,) float
        (m0, m1, m2): drag torque per rotor ``m0 + m1 n + m2 n^2``, N m, ``n`` in RPM.
    thrust_to_torque : float
        m: drag torque per newton of thrust (the firmware's ``THRUST2TORQUE``).
    rotor_dynamics : (4,) float
        (c1, c2, c3, c4): ``n_dot = c1 (n_c - n) + c2 (n_c^2 - n^2)`` when the command
        ``n_c`` exceeds ``n``, else with ``c3, c4``; 1/s and 1/(s RPM).
    rotor_time_constant : float
        s: the first-order fit ``n_dot = (n_c - n) / T`` (``1 / rotor_dyn_coef_simple``).
    drag : (3,) float
        Diagonal of the linear drag matrix, N s/m (negative): body force ``D R^T v``.
    mixing_matrix : 3 x 4 float
        Signs of each motor's roll, pitch, yaw moment (FLU; see the module docstring).
    pwm_min, pwm_max : int
        PWM ratio range of a motor (of 65535).
    thrust_min, thrust_max : float
        N per motor: the firmware's compensated thrust range.
    vmotor_to_thrust : (4,) float
        Cubic ``thrust = a0 + a1 v + a2 v^2 + a3 v^3``, N, of the motor voltage ``v`` in V
        (``v = v_battery * pwm / 65535``).
    vmotor_to_rpm : (2,) float
        Linear ``n = b0 + b1 v``, RPM.
    prop_radius : float
        m.
    prop_inertia : float
        kg m^2: one propeller (with rotor) about its axis.
    firmware_defconfig : str
        The firmware configuration whose platform constants (arm, mass, thrust curve)
        describe this variant.
    firmware_options : tuple of str
        kbuild lines added to that configuration (the propeller setup).
    source : str
        Where the numbers come from.
    """

    name: str
    mass: float
    moment_arm: float
    inertia: Vec3
    rpm_to_thrust: Vec3
    rpm_to_torque: Vec3
    thrust_to_torque: float
    rotor_dynamics: Vec4
    rotor_time_constant: float
    drag: Vec3
    thrust_min: float
    thrust_max: float
    vmotor_to_thrust: Vec4
    vmotor_to_rpm: tuple[float, float]
    prop_radius: float
    prop_inertia: float
    firmware_defconfig: str
    firmware_options: tuple[str, ...] = ()
    gravity: float = 9.81
    pwm_min: int = 7000
    pwm_max: int = 65535
    mixing_matrix: tuple[Vec4, Vec4, Vec4] = _MIXING
    source: str = field(default="")

    def __post_init__(self) -> None:
        if not self.source:
            object.__setattr__(
                self,
                "source",
                f"drone-models {DRONE_MODELS_VERSION}, drone_models/data/params.toml "
                f"[{self.name}] (MIT)",
            )

    def rotor_thrust(self, speed: float) -> float:
        """Thrust of one rotor at ``speed`` rad/s, N.

        Examples
        --------
        >>> v = vehicle("cf2x_L250")
        >>> round(v.rotor_thrust(v.hover_speed) * 4 / v.gravity, 6) == v.mass
        True
        """
        n = speed / RPM
        k0, k1, k2 = self.rpm_to_thrust
        return k0 + k1 * n + k2 * n * n

    def speed_for_thrust(self, thrust: float) -> float:
        """Rotor speed (rad/s) giving ``thrust`` N: the larger root of the thrust curve.

        Raises
        ------
        ScenarioError
            If the curve cannot give ``thrust`` (below its minimum).
        """
        k0, k1, k2 = self.rpm_to_thrust
        if not k2 > 0.0:
            raise ScenarioError(
                f"{self.name}'s rpm_to_thrust {self.rpm_to_thrust} has no positive quadratic "
                f"term: it cannot be inverted for a rotor speed"
            )
        disc = k1 * k1 - 4.0 * k2 * (k0 - thrust)
        if disc < 0.0:
            raise ScenarioError(
                f"thrust {thrust!r} N is below what {self.name}'s thrust curve can give"
            )
        return (-k1 + math.sqrt(disc)) / (2.0 * k2) * RPM

    @property
    def speed_min(self) -> float:
        """Least rotor speed, rad/s: that of :attr:`thrust_min` (the idle motor)."""
        return self.speed_for_thrust(self.thrust_min)

    @property
    def speed_max(self) -> float:
        """Largest rotor speed, rad/s: that of :attr:`thrust_max` (a motor at full PWM)."""
        return self.speed_for_thrust(self.thrust_max)

    @property
    def hover_speed(self) -> float:
        """Rotor speed (rad/s) at which four rotors carry the weight ``m g``."""
        return self.speed_for_thrust(self.mass * self.gravity / 4.0)

    def motor_thrust(self, pwm: float, battery_voltage: float) -> float:
        """Thrust (N) of one motor at PWM ratio ``pwm`` (of 65535) and ``battery_voltage`` V,
        by :attr:`vmotor_to_thrust`; 0 at or below zero PWM."""
        if pwm <= 0.0:
            return 0.0
        v = battery_voltage * pwm / 65535.0
        a0, a1, a2, a3 = self.vmotor_to_thrust
        return max(0.0, a0 + v * (a1 + v * (a2 + v * a3)))


def _cf2x(name: str, **kw: object) -> CrazyflieVehicle:
    base: dict[str, object] = {
        "moment_arm": 0.03253,
        "inertia": (16.8e-6, 16.8e-6, 29.8e-6),
        "thrust_min": 0.012817578393224994,
        "thrust_max": 0.12,
        "firmware_defconfig": "cf2_defconfig",
    }
    base.update(kw)
    return CrazyflieVehicle(name=name, **base)  # type: ignore[arg-type]


#: The four variants by name.
VEHICLES: dict[str, CrazyflieVehicle] = {
    v.name: v
    for v in (
        _cf2x(
            "cf2x_L250",
            mass=0.0319,
            rpm_to_thrust=(0.0, -5.382196214637237e-7, 2.4582929831265485e-10),
            rpm_to_torque=(0.0, 1.410454111996297e-9, 1.4592584373980652e-12),
            thrust_to_torque=0.007350862856566459,
            rotor_dynamics=(7.355623702172756, 0.0, 0.0, 0.00024443862952110715),
            rotor_time_constant=1.0 / 6.886705423469015,
            drag=(-0.01471782, -0.01471782, -0.01277641),
            vmotor_to_thrust=(
                -0.014830744918356092,
                0.04724465241828281,
                -0.01847364358025878,
                0.005960923942142,
            ),
            vmotor_to_rpm=(2968.1791506049194, 6647.948592402306),
            prop_radius=23.55e-3,
            prop_inertia=34.52e-9,
            firmware_options=("CONFIG_CRAZYFLIE_LEGACY_PROPELLERS=y",),
        ),
        _cf2x(
            "cf2x_P250",
            mass=0.0318,
            rpm_to_thrust=(0.0, -3.6200226530383495e-7, 1.6060924304100328e-10),
            rpm_to_torque=(0.0, -2.2665265829562245e-9, 1.1149485566919186e-12),
            thrust_to_torque=0.0069928948992470565,
            rotor_dynamics=(5.172596691828673, 8.14774234381285e-5, 0.0, 0.0002095253491455741),
            rotor_time_constant=1.0 / 7.709730027690284,
            drag=(-0.01351483, -0.01351483, -0.01677452),
            vmotor_to_thrust=(
                -0.02476537915958403,
                0.06523793527519485,
                -0.026792504967750107,
                0.006776789303971145,
            ),
            vmotor_to_rpm=(4657.542534331524, 7536.161830990926),
            prop_radius=23.4e-3,
            prop_inertia=26.97e-9,  # 2.1+ propellers: cf2_defconfig's default setup
        ),
        _cf2x(
            "cf2x_T350",
            mass=0.0379,
            rpm_to_thrust=(0.0, -7.167227176573658e-7, 2.9401303690194613e-10),
            rpm_to_torque=(0.0, 5.815894847811497e-10, 1.331813874166509e-12),
            thrust_to_torque=0.005355990836477486,
            rotor_dynamics=(11.374753209400291, 0.0, 0.0, 0.00037867688499079635),
            rotor_time_constant=1.0 / 11.352970450445243,
            drag=(-0.01556697, -0.01556697, -0.02191672),
            thrust_min=0.01922636758983749,
            thrust_max=0.18,
            vmotor_to_thrust=(
                0.006728127583707208,
                0.01011557616217668,
                0.010263198062061085,
                0.0028358638322392503,
            ),
            vmotor_to_rpm=(2977.884883031915, 8101.0293594093055),
            prop_radius=25.4e-3,
            prop_inertia=38.93e-9,
            firmware_options=("CONFIG_CRAZYFLIE_THRUST_UPGRADE_KIT=y",),
        ),
        CrazyflieVehicle(
            name="cf21B_500",
            mass=0.04338,
            moment_arm=0.035355,
            inertia=(25e-6, 28e-6, 49e-6),
            rpm_to_thrust=(0.0, -3.133427287299859e-7, 4.407354891648379e-10),
            rpm_to_torque=(0.0, 1.65886356219615e-9, 2.4693477924534137e-12),
            thrust_to_torque=0.00593893393599368,
            rotor_dynamics=(
                13.996001897562685,
                0.00011093207920685363,
                5.933168530682111,
                0.00031951312393561264,
            ),
            rotor_time_constant=1.0 / 15.416891997523813,
            drag=(-0.02149163, -0.02149163, -0.02359736),
            thrust_min=0.02136263065537499,
            thrust_max=0.2,
            vmotor_to_thrust=(
                -0.014058926705279723,
                0.04265273261724981,
                0.0018327760144017432,
                0.0020576974784587178,
            ),
            vmotor_to_rpm=(2938.3995608848436, 6001.834195381014),
            prop_radius=27.5e-3,
            prop_inertia=38.93e-9,
            firmware_defconfig="cf21bl_defconfig",
        ),
    )
}


def scaled_vehicle(
    base: CrazyflieVehicle,
    *,
    mass: float = 1.0,
    inertia: float = 1.0,
    lift_coefficient: float = 1.0,
    drag_coefficient: float = 1.0,
    rotor_time_constant: float = 1.0,
) -> CrazyflieVehicle:
    """``base`` with the factors of a scenario's ``[mismatch]`` (dimensionless, 1 = none):
    the mass and the three moments of inertia, the thrust polynomial
    (:attr:`~CrazyflieVehicle.rpm_to_thrust`, every coefficient), the torque polynomial
    and the rotor lag (:attr:`~CrazyflieVehicle.rotor_dynamics` divided by the factor,
    :attr:`~CrazyflieVehicle.rotor_time_constant` multiplied).

    Examples
    --------
    >>> v = scaled_vehicle(vehicle("cf21B_500"), mass=1.2)
    >>> round(v.mass, 6), v.inertia == vehicle("cf21B_500").inertia
    (0.052056, True)
    """
    factors = (mass, inertia, lift_coefficient, drag_coefficient, rotor_time_constant)
    if all(f == 1.0 for f in factors):
        return base
    c1, c2, c3, c4 = base.rotor_dynamics
    t = rotor_time_constant
    return replace(
        base,
        mass=base.mass * mass,
        inertia=(base.inertia[0] * inertia, base.inertia[1] * inertia, base.inertia[2] * inertia),
        rpm_to_thrust=(
            base.rpm_to_thrust[0] * lift_coefficient,
            base.rpm_to_thrust[1] * lift_coefficient,
            base.rpm_to_thrust[2] * lift_coefficient,
        ),
        rpm_to_torque=(
            base.rpm_to_torque[0] * drag_coefficient,
            base.rpm_to_torque[1] * drag_coefficient,
            base.rpm_to_torque[2] * drag_coefficient,
        ),
        rotor_dynamics=(c1 / t, c2 / t, c3 / t, c4 / t),
        rotor_time_constant=base.rotor_time_constant * t,
    )


def vehicle(name: str) -> CrazyflieVehicle:
    """The preset named ``name`` (one of :data:`VEHICLES`).

    Examples
    --------
    >>> vehicle("cf21B_500").mass
    0.04338
    >>> vehicle("cf3")
    Traceback (most recent call last):
    ...
    rpfc.errors.ScenarioError: unknown Crazyflie vehicle 'cf3'; one of cf2x_L250, ...
    """
    try:
        return VEHICLES[name]
    except KeyError:
        raise ScenarioError(
            f"unknown Crazyflie vehicle {name!r}; one of {', '.join(VEHICLES)}"
        ) from None
