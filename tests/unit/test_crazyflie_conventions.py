"""rpfc.crazyflie.conventions against closed forms and an independent library (scipy's
rotations): the firmware's frames, its legacy pitch, degrees, G, the quaternion, the setpoint,
and the output chain (thrust compensation, PWM curve, rotor speed)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from rpfc.crazyflie.conventions import (
    FIRMWARE_G,
    battery_compensated_pwm,
    euler_to_quaternion,
    firmware_setpoint,
    firmware_state,
    rotor_command,
)
from rpfc.crazyflie.vehicles import VEHICLES, vehicle
from rpfc.errors import ScenarioError
from rpfc.quadrotor.dynamics import rotation_body_to_inertial

D = np.diag([1.0, -1.0, -1.0])
H = math.sqrt(0.5)


def state(phi=0.0, theta=0.0, psi=0.0, rates=(0.0, 0.0, 0.0), pos=(0.0, 0.0, 0.0), vel=(0, 0, 0)):
    x = np.zeros(16)
    x[0:3], x[3:6], x[6:9], x[9:12] = pos, vel, (phi, theta, psi), rates
    return x


@pytest.mark.parametrize(
    ("angles", "wxyz"),
    [
        ((0.0, 0.0, math.pi / 2), (H, 0.0, 0.0, H)),  # yaw 90 deg about z (down)
        ((math.pi / 2, 0.0, 0.0), (H, H, 0.0, 0.0)),  # roll 90 deg about x
        ((0.0, math.pi / 2, 0.0), (H, 0.0, H, 0.0)),  # pitch 90 deg about y
        ((0.0, 0.0, math.pi), (0.0, 0.0, 0.0, 1.0)),
    ],
)
def test_quaternion_of_known_rotations(angles, wxyz):
    assert_allclose(euler_to_quaternion(*angles), wxyz, atol=1e-15)


def test_quaternion_equals_scipy_and_firmware_frame_is_D_R_D():
    rng = np.random.default_rng(7)
    for _ in range(200):
        phi, theta, psi = rng.uniform(-3.0, 3.0), rng.uniform(-1.5, 1.5), rng.uniform(-3.0, 3.0)
        w, x, y, z = euler_to_quaternion(phi, theta, psi)
        R = rotation_body_to_inertial(phi, theta, psi)
        assert_allclose(Rotation.from_quat([x, y, z, w]).as_matrix(), R, atol=1e-14)
        qfw = firmware_state(state(phi, theta, psi)).quaternion  # (x, y, z, w)
        assert_allclose(Rotation.from_quat(qfw).as_matrix(), D @ R @ D, atol=1e-14)


def test_yaw_right_is_negative_firmware_yaw():
    s = firmware_state(state(psi=math.pi / 2))  # nose east; firmware y is west
    assert_allclose(s.quaternion, (0.0, 0.0, -H, H), atol=1e-15)
    assert_allclose(s.attitude, (0.0, 0.0, -90.0), atol=1e-12)
    nose = Rotation.from_quat(s.quaternion).apply([1.0, 0.0, 0.0])
    assert_allclose(nose, (0.0, -1.0, 0.0), atol=1e-15)  # east = -y of (north, west, up)


def test_legacy_pitch_is_positive_nose_up_and_quaternion_is_not_inverted():
    th = math.radians(10.0)
    s = firmware_state(state(theta=th))
    assert_allclose(s.attitude, (0.0, 10.0, 0.0), atol=1e-12)
    nose = Rotation.from_quat(s.quaternion).apply([1.0, 0.0, 0.0])
    assert_allclose(nose, (math.cos(th), 0.0, math.sin(th)), atol=1e-15)  # nose up (z up)
    # the right-hand pitch about y_FLU (left) of that quaternion is -10 degrees
    _, pitch, _ = Rotation.from_quat(s.quaternion).as_euler("ZYX", degrees=True)
    assert pitch == pytest.approx(-10.0, abs=1e-12)


def test_legacy_attitude_equals_the_firmware_estimators_formula():
    """The estimator's Euler angles from its quaternion: roll, -pitch (legacy), yaw."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        a = rng.uniform(-1.4, 1.4, 3)
        s = firmware_state(state(*a))
        qx, qy, qz, qw = s.quaternion
        yaw = math.atan2(2 * (qx * qy + qw * qz), qw * qw + qx * qx - qy * qy - qz * qz)
        pitch = math.asin(-2 * (qx * qz - qw * qy))
        roll = math.atan2(2 * (qy * qz + qw * qx), qw * qw - qx * qx - qy * qy + qz * qz)
        assert_allclose(s.attitude, np.degrees([roll, -pitch, yaw]), atol=1e-10)


def test_position_velocity_gyro_units_and_frames():
    s = firmware_state(state(rates=(1.0, 0.5, -0.25), pos=(1.0, 2.0, -3.0), vel=(0.1, 0.2, 0.3)))
    assert s.position == (1.0, -2.0, 3.0)  # x north, y west, z up
    assert s.velocity == (0.1, -0.2, -0.3)
    assert_allclose(s.gyro, (180 / math.pi, -90 / math.pi, 45 / math.pi), rtol=1e-15)


def test_accelerometer_and_acceleration_in_G():
    s = firmware_state(state())
    assert_allclose(s.specific_force, (0.0, 0.0, 1.0), atol=1e-15)
    assert s.acc == (0.0, 0.0, 0.0)
    phi = math.radians(20)  # right side down: the left (+y_FLU) side up, gravity seen on +y
    assert_allclose(firmware_state(state(phi=phi)).specific_force,
                    (0.0, math.sin(phi), math.cos(phi)), atol=1e-15)  # fmt: skip
    up = firmware_state(state(), acceleration=[0.0, 0.0, -1.0])  # 1 m/s^2 upwards (NED)
    assert_allclose(up.acc, (0.0, 0.0, 1.0 / FIRMWARE_G), rtol=1e-15)
    assert_allclose(up.specific_force, (0.0, 0.0, (FIRMWARE_G + 1.0) / FIRMWARE_G), rtol=1e-15)


def test_setpoint_and_bad_inputs():
    sp = firmware_setpoint([1.0, 2.0, -0.5], yaw=math.radians(30), velocity=[0.0, 1.0, 0.0],
                           acceleration=[0.0, 0.0, -2.0])  # fmt: skip
    assert sp.position == (1.0, -2.0, 0.5)
    assert sp.velocity == (0.0, -1.0, -0.0)
    assert sp.acceleration == (0.0, -0.0, 2.0)
    assert sp.yaw == pytest.approx(-30.0, abs=1e-12)
    with pytest.raises(ScenarioError, match="setpoint position must be 3 finite"):
        firmware_setpoint([0.0, float("nan"), 0.0])
    with pytest.raises(ScenarioError, match="setpoint yaw"):
        firmware_setpoint([0.0, 0.0, 0.0], yaw=float("inf"))
    with pytest.raises(ScenarioError, match="state must be a finite vector"):
        firmware_state(np.zeros(5))


@pytest.mark.parametrize("name", list(VEHICLES))
def test_motor_voltage_root_equals_numpy_roots(name):
    v = vehicle(name)
    a0, a1, a2, a3 = v.vmotor_to_thrust
    for vbat in (3.2, 3.8, 4.2):
        for ratio in (0.2, 0.5, 0.9):
            thrust = ratio * v.thrust_max
            pwm = battery_compensated_pwm(ratio * 65535, v, vbat)
            roots = np.roots([a3, a2, a1, a0 - thrust])
            real = [r.real for r in roots if abs(r.imag) < 1e-9 and 0.0 < r.real < 10.0]
            assert len(real) == 1, roots
            assert pwm == int(65535 * real[0] / vbat)  # truncated, as the firmware's C
            # the vehicle's curve gives the thrust back, within one PWM count
            count = v.motor_thrust(pwm + 1, vbat) - v.motor_thrust(pwm, vbat)
            assert 0.0 <= thrust - v.motor_thrust(pwm, vbat) <= count


def test_compensation_floors():
    v = vehicle("cf2x_P250")
    below = v.thrust_min / v.thrust_max * 65535 * 0.99
    assert battery_compensated_pwm(below, v, 3.8) == 0
    assert battery_compensated_pwm(30000, v, 1.9) == 0  # a dead battery: no compensation
    with pytest.raises(ScenarioError, match="battery_voltage"):
        battery_compensated_pwm(30000, v, 0.0)


@pytest.mark.parametrize("name", list(VEHICLES))
def test_rotor_command_and_hover_speed_closed_forms(name):
    v = vehicle(name)
    k0, k1, k2 = v.rpm_to_thrust
    n = v.hover_speed * 60 / (2 * math.pi)
    assert 4 * (k0 + k1 * n + k2 * n * n) == pytest.approx(v.mass * v.gravity, rel=1e-13)
    assert n == pytest.approx(max(np.roots([k2, k1, k0 - v.mass * v.gravity / 4]).real), rel=1e-12)
    speed = rotor_command(40000, v, 3.8)
    assert v.rotor_thrust(speed) == pytest.approx(v.motor_thrust(40000, 3.8), rel=1e-12)
    assert rotor_command(0, v, 3.8) == 0.0
