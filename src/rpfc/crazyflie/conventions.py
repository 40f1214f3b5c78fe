"""The one place where rpfc's state meets the Crazyflie firmware's conventions.

**rpfc** (docs/conventions.md): world NED (z down), body forward-right-down (FRD), Euler
angles ``(Phi, Theta, Psi)`` Z-Y-X in rad, body rates in rad/s, SI units.

**The firmware** (``stabilizer_types.h``): world z up, body forward-left-up (FLU), SI units
for position (m, in ``state_t`` and ``setpoint_t``; its compressed logs and radio packets use
mm), velocity (m/s) and force/torque setpoints; but angles in **degrees**,
gyro rates in **deg/s**, accelerations in **G** (9.81 m/s^2), and ``state_t.attitude`` in the
*legacy* CF2 convention, whose **pitch is inverted** (positive nose up, the opposite of the
right-hand rule about y_FLU); ``state_t.attitudeQuaternion`` is not inverted (``x, y, z, w``,
body to world).

The firmware world frame used here is rpfc's NED turned by 180 degrees about north: x north,
y west, z up; the body FLU frame is FRD turned by 180 degrees about x_body. With
``D = diag(1, -1, -1)``::

    p_fw = D p,   v_fw = D v,   omega_fw = D omega,   R_fw = D R D

so that ``roll_fw = Phi``, the right-hand pitch ``pitch_fw = -Theta``, ``yaw_fw = -Psi``, and the
firmware's legacy attitude is ``(Phi, Theta, -Psi)`` in degrees. The quaternion of ``R_fw``
is rpfc's ``(w, x, y, z)`` with ``y`` and ``z`` negated. The firmware's controllers only need
a right-handed z-up frame: the choice of north for x keeps rpfc's yaw 0 as the firmware's.

**Yaw setpoint**: ``setpoint_t.attitude.yaw`` in degrees about z up (counter-clockwise seen
from above), read when ``setpoint_t.mode.yaw`` is ``modeAbs``: ``yaw_fw = -degrees(Psi_c)``
(:func:`firmware_setpoint`), ``Psi_c = -radians(yaw_fw)`` (:func:`yaw_from_setpoint`; the
exported app's C does the same once per position update).

**Output side**: a controller's ``control_t`` becomes per-motor thrust *ratios* (of
``THRUST_MAX``, 0..65535) in the firmware's ``powerDistribution``; the firmware's motor
driver turns a ratio into a PWM ratio that gives that thrust at the present battery voltage
(:func:`battery_compensated_pwm`, a restatement of its thrust-compensation rule on the
vehicle's own thrust curve); ``powerDistributionCap`` limits it to 16 bits; the vehicle's
motor then gives thrust by its PWM curve (:meth:`CrazyflieVehicle.motor_thrust`), and the
rotor speed command of rpfc's plant is the speed of that thrust on the rotor's thrust curve
(:meth:`CrazyflieVehicle.speed_for_thrust`; 0 when the thrust is 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpfc.errors import ScenarioError
from rpfc.quadrotor.cf_vehicles import CrazyflieVehicle
from rpfc.quadrotor.dynamics import rotation_body_to_inertial

__all__ = [
    "FIRMWARE_G",
    "FirmwareSetpoint",
    "FirmwareState",
    "battery_compensated_pwm",
    "euler_to_quaternion",
    "firmware_setpoint",
    "firmware_state",
    "rotor_command",
    "yaw_from_setpoint",
]

FloatArray = NDArray[np.float64]

#: The firmware's ``GRAVITY_MAGNITUDE`` (m/s^2): its unit G of accelerations.
FIRMWARE_G = 9.81
#: rpfc's world and body frames to the firmware's (a half turn about x).
_D = np.array([1.0, -1.0, -1.0])


def euler_to_quaternion(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """Unit quaternion ``(w, x, y, z)`` of ``R_t = Rz(Psi) Ry(Theta) Rx(Phi)`` (rpfc's eq. 63).

    Examples
    --------
    A quarter turn of yaw (nose from north to east):

    >>> [round(c, 12) for c in euler_to_quaternion(0.0, 0.0, math.pi / 2)]
    [0.707106781187, 0.0, 0.0, 0.707106781187]
    """
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


@dataclass(frozen=True)
class FirmwareState:
    """rpfc's state in the firmware's units and frames (what ``state_t`` and
    ``sensorData_t`` hold).

    Attributes
    ----------
    position : (3,) float
        m, world (x north, y west, z up).
    velocity : (3,) float
        m/s, world.
    quaternion : (4,) float
        ``(x, y, z, w)``, body FLU to world (``state_t.attitudeQuaternion``).
    attitude : (3,) float
        ``(roll, pitch, yaw)`` in degrees, legacy convention: pitch positive nose up.
    gyro : (3,) float
        Body rates about x, y, z of FLU, deg/s (``sensorData_t.gyro``).
    acc : (3,) float
        World acceleration in G, gravity not included (``state_t.acc``).
    specific_force : (3,) float
        Accelerometer reading in G, body FLU (``sensorData_t.acc``; ``(0, 0, 1)`` at rest).
    """

    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    attitude: tuple[float, float, float]
    gyro: tuple[float, float, float]
    acc: tuple[float, float, float]
    specific_force: tuple[float, float, float]


def _vec3(a: ArrayLike) -> tuple[float, float, float]:
    v = np.asarray(a, dtype=float).reshape(3)
    return (float(v[0]), float(v[1]), float(v[2]))


def firmware_state(x: ArrayLike, acceleration: ArrayLike | None = None) -> FirmwareState:
    """The firmware's view of rpfc's vehicle state ``x`` (length 16, or at least 12).

    Parameters
    ----------
    x : array_like
        rpfc's state: NED position, velocity, Euler angles (rad), FRD body rates (rad/s).
    acceleration : array_like, optional
        The vehicle's NED acceleration (m/s^2), for the accelerometer; default at rest (0).

    Examples
    --------
    Nose 10 degrees up, yawed 30 degrees right, rolling right at 1 rad/s:

    >>> x = np.zeros(16); x[7] = math.radians(10); x[8] = math.radians(30); x[9] = 1.0
    >>> s = firmware_state(x)
    >>> [round(a, 9) for a in s.attitude], [round(g, 6) for g in s.gyro]
    ([0.0, 10.0, -30.0], [57.29578, -0.0, -0.0])
    """
    s = np.asarray(x, dtype=float)
    if s.ndim != 1 or s.size < 12 or not np.all(np.isfinite(s[:12])):
        raise ScenarioError(f"state must be a finite vector of at least 12 entries, got {s!r}")
    phi, theta, psi = (float(a) for a in s[6:9])
    w, qx, qy, qz = euler_to_quaternion(phi, theta, psi)
    acc = np.zeros(3) if acceleration is None else np.asarray(acceleration, dtype=float)
    if acc.shape != (3,) or not np.all(np.isfinite(acc)):
        raise ScenarioError(f"acceleration must be 3 finite numbers (m/s^2), got {acc!r}")
    acc_fw = _D * acc
    # Body-to-world rotation of the firmware, R_fw = D R_t D (module docstring).
    r_fw = _D[:, None] * rotation_body_to_inertial(phi, theta, psi) * _D[None, :]
    specific = r_fw.T @ (acc_fw + np.array([0.0, 0.0, FIRMWARE_G])) / FIRMWARE_G
    return FirmwareState(
        position=_vec3(_D * s[0:3]),
        velocity=_vec3(_D * s[3:6]),
        quaternion=(qx, -qy, -qz, w),
        attitude=(math.degrees(phi), math.degrees(theta), -math.degrees(psi)),
        gyro=_vec3(np.degrees(_D * s[9:12])),
        acc=_vec3(acc_fw / FIRMWARE_G),
        specific_force=_vec3(specific),
    )


@dataclass(frozen=True)
class FirmwareSetpoint:
    """A position setpoint in the firmware's units (``setpoint_t`` in absolute position mode,
    with velocity and acceleration feedforward and an absolute yaw).

    Attributes
    ----------
    position, velocity, acceleration : (3,) float
        m, m/s, m/s^2, world (x north, y west, z up).
    yaw : float
        Degrees, about z up (``setpoint_t.attitude.yaw``).
    """

    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    acceleration: tuple[float, float, float]
    yaw: float


def firmware_setpoint(
    position: ArrayLike,
    yaw: float = 0.0,
    velocity: ArrayLike | None = None,
    acceleration: ArrayLike | None = None,
) -> FirmwareSetpoint:
    """A position command in rpfc's terms (NED, m; yaw ``Psi_c`` in rad, nose right positive)
    as the firmware's setpoint.

    Examples
    --------
    Two metres up, yaw 90 degrees to the right (east):

    >>> sp = firmware_setpoint([0.0, 0.0, -2.0], yaw=math.pi / 2)
    >>> sp.position, sp.yaw
    ((0.0, -0.0, 2.0), -90.0)
    """
    vel = np.zeros(3) if velocity is None else velocity
    acc = np.zeros(3) if acceleration is None else acceleration
    parts = {"position": position, "velocity": vel, "acceleration": acc}
    out = {}
    for name, value in parts.items():
        v = np.asarray(value, dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ScenarioError(f"setpoint {name} must be 3 finite numbers (NED), got {v!r}")
        out[name] = _vec3(_D * v)
    if not math.isfinite(yaw):
        raise ScenarioError(f"setpoint yaw must be a finite angle in rad, got {yaw!r}")
    return FirmwareSetpoint(yaw=-math.degrees(yaw), **out)


def _motor_voltage(vehicle: CrazyflieVehicle, thrust: float) -> float:
    """The motor voltage (V) at which the vehicle's cubic PWM curve gives ``thrust`` N: the
    real root of ``a3 v^3 + a2 v^2 + a1 v + a0 - thrust`` (Cardano; the curve is increasing
    over the motor's range, so the root is unique there)."""
    a0, a1, a2, a3 = vehicle.vmotor_to_thrust
    b, c, d = a2 / a3, a1 / a3, (a0 - thrust) / a3
    p = c - b * b / 3.0  # depressed cubic t^3 + p t + q, v = t - b/3
    q = 2.0 * b**3 / 27.0 - b * c / 3.0 + d
    disc = (q / 2.0) ** 2 + (p / 3.0) ** 3
    if disc >= 0.0:
        s = math.sqrt(disc)
        t = math.cbrt(-q / 2.0 + s) + math.cbrt(-q / 2.0 - s)
    else:  # three real roots: take the largest (the increasing branch)
        r = 2.0 * math.sqrt(-p / 3.0)
        t = r * math.cos(math.acos(3.0 * q / (p * r)) / 3.0)
    return t - b / 3.0


def battery_compensated_pwm(ratio: float, vehicle: CrazyflieVehicle, battery_voltage: float) -> int:
    """The PWM ratio (of 65535, not yet capped) the firmware's motor driver sends for the
    thrust ratio ``ratio`` (of ``thrust_max``) at ``battery_voltage`` V.

    The rule of the firmware's thrust compensation (``CONFIG_ENABLE_THRUST_BAT_COMPENSATED``):
    the thrust asked for is ``ratio / 65535 * thrust_max``; below ``thrust_min`` the motor
    gets 0; else the PWM ratio is ``65535 * v / battery_voltage`` with ``v`` the motor voltage
    of that thrust on the PWM curve, truncated to an integer as the firmware's C does; below
    2 V of battery the firmware sends 0.

    Examples
    --------
    >>> from rpfc.quadrotor.cf_vehicles import vehicle
    >>> v = vehicle("cf2x_P250")
    >>> pwm = battery_compensated_pwm(32768, v, 3.8)
    >>> round(v.motor_thrust(pwm, 3.8), 4)
    0.06
    """
    if not (math.isfinite(battery_voltage) and battery_voltage > 0.0):
        raise ScenarioError(f"battery_voltage must be positive (V), got {battery_voltage!r}")
    if battery_voltage < 2.0:
        return 0
    thrust = ratio / 65535.0 * vehicle.thrust_max
    if thrust < vehicle.thrust_min:
        return 0
    return int(65535.0 * _motor_voltage(vehicle, thrust) / battery_voltage)


def rotor_command(pwm: float, vehicle: CrazyflieVehicle, battery_voltage: float) -> float:
    """Rotor speed command (rad/s) for rpfc's plant from a motor's PWM ratio: the speed of
    the thrust the motor gives (0 for no thrust).

    Examples
    --------
    >>> from rpfc.quadrotor.cf_vehicles import vehicle
    >>> v = vehicle("cf2x_L250")
    >>> round(v.rotor_thrust(rotor_command(40000, v, 3.8)) / v.motor_thrust(40000, 3.8), 12)
    1.0
    """
    thrust = vehicle.motor_thrust(pwm, battery_voltage)
    return vehicle.speed_for_thrust(thrust) if thrust > 0.0 else 0.0


def yaw_from_setpoint(yaw: float) -> float:
    """rpfc's yaw command ``Psi_c`` (rad, NED, nose right positive) of the firmware's
    ``setpoint_t.attitude.yaw`` (degrees, z up): the inverse of :func:`firmware_setpoint`'s.

    Examples
    --------
    >>> yaw_from_setpoint(-90.0) == math.pi / 2
    True

    Raises
    ------
    ScenarioError
        A yaw that is not a finite number.
    """
    if not math.isfinite(yaw):
        raise ScenarioError(f"setpoint yaw must be a finite angle in degrees, got {yaw!r}")
    return -math.radians(yaw)
