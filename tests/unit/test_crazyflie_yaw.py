"""The yaw command through rpfc's Crazyflie cascade: the attitude-command generator turned
into the commanded-yaw frame, the wrapped yaw error, the firmware's yaw setpoint, and the
firmware's yaw setpoint (the flights: tests/integration/test_crazyflie_yaw_flight.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from rpfc.crazyflie.conventions import firmware_setpoint, yaw_from_setpoint
from rpfc.crazyflie.flight import SETPOINTS, YAW_STEP, YAW_STEP_TIME
from rpfc.crazyflie.library import MixerController
from rpfc.crazyflie.vehicles import vehicle
from rpfc.errors import ScenarioError
from rpfc.quadrotor.cascade import attitude_command_into
from rpfc.quadrotor.cf_design import wrap_yaw_command, yaw_attitude_command_into
from rpfc.quadrotor.params import P_G, P_M

MASS, G = 0.04338, 9.81


def _params() -> np.ndarray:
    p = np.zeros(9)
    p[P_M], p[P_G] = MASS, G
    return p


def _command(f_u, psi_c):
    eta = np.zeros(3)
    fz = yaw_attitude_command_into(np.asarray(f_u, float), psi_c, _params(), np.zeros(3), eta)
    return eta, fz


def test_yaw_zero_is_the_papers_generator_bit_for_bit():
    rng = np.random.default_rng(7)
    for f_u in rng.normal(0.0, 0.2, (50, 3)):
        ref = np.zeros(3)
        fz_ref = attitude_command_into(f_u, _params(), ref)
        eta, fz = _command(f_u, 0.0)
        assert fz == fz_ref
        assert np.array_equal(eta, ref)


def test_a_force_north_at_yaw_90_tilts_as_a_force_east_at_yaw_0():
    # by symmetry: the vehicle turned nose east sees north on its left (body -y)
    a = 0.1
    east, fz_e = _command([0.0, a, 0.0], 0.0)
    north, fz_n = _command([a, 0.0, 0.0], 0.5 * math.pi)
    assert fz_n == pytest.approx(fz_e, rel=1e-15)
    # nose east, force north = to its left: roll left (-Phi), no pitch
    assert north[0] == pytest.approx(-east[0], abs=1e-15)
    assert north[1] == pytest.approx(east[1], abs=1e-15)
    assert north[2] == 0.5 * math.pi
    # and the closed form: sin(Phi_c) = -a / |f|, Theta_c = 0
    f = math.hypot(a, MASS * G)
    assert north[0] == pytest.approx(-math.asin(a / f), rel=1e-14)


@settings(max_examples=200, deadline=None)
@given(
    fx=st.floats(-0.3, 0.3),
    fy=st.floats(-0.3, 0.3),
    fz=st.floats(-0.3, 0.3),
    psi=st.floats(-math.pi, math.pi),
)
def test_the_command_reproduces_the_force_through_the_third_column(fx, fy, fz, psi):
    """-F_z R(eta_c) e3 = f_u - M g e3, R from scipy's intrinsic Z-Y-X rotation."""
    f_u = np.array([fx, fy, fz])
    eta, thrust = _command(f_u, psi)
    r = Rotation.from_euler("ZYX", [eta[2], eta[1], eta[0]]).as_matrix()
    f = f_u - np.array([0.0, 0.0, MASS * G])  # (76)
    assert eta[2] == psi
    assert_allclose(-thrust * r[:, 2], f, atol=1e-14)


@pytest.mark.parametrize(
    ("psi_c", "psi", "expected"),
    [
        (0.3, 0.1, 0.3),  # inside: unchanged
        (math.pi, 0.0, math.pi),  # the error pi is kept (the interval's closed end)
        (-math.pi, 0.0, math.pi),  # -pi is not in (-pi, pi]: turned to +pi
        (0.75 * math.pi, -0.75 * math.pi, -1.25 * math.pi),  # across +-180: the short way
        (0.1, 4.0 * math.pi, 4.0 * math.pi + 0.1),  # a yaw wound twice
    ],
)
def test_wrap_yaw_command_closed_forms(psi_c, psi, expected):
    assert wrap_yaw_command(psi_c, psi) == pytest.approx(expected, rel=1e-15)


@settings(max_examples=200, deadline=None)
@given(psi_c=st.floats(-20.0, 20.0), psi=st.floats(-20.0, 20.0))
def test_wrapped_error_is_in_the_half_open_interval_and_the_same_angle(psi_c, psi):
    w = wrap_yaw_command(psi_c, psi)
    e = w - psi
    assert -math.pi - 1e-12 < e <= math.pi + 1e-12
    k = (w - psi_c) / (2.0 * math.pi)
    assert k == pytest.approx(round(k), abs=1e-12)


def test_firmware_yaw_setpoint_round_trip_and_sign():
    # rpfc's Psi_c nose right (east) is the firmware's yaw -90 deg (z up, counter-clockwise)
    sp = firmware_setpoint([0.0, 0.0, -1.0], yaw=0.5 * math.pi)
    assert sp.yaw == pytest.approx(-90.0, rel=1e-15)
    assert yaw_from_setpoint(sp.yaw) == pytest.approx(0.5 * math.pi, rel=1e-15)
    with pytest.raises(ScenarioError, match="yaw"):
        yaw_from_setpoint(math.nan)


def test_a_nonfinite_yaw_command_is_a_typed_error():
    v = vehicle("cf21B_500")
    c = MixerController(v, "rpfc")
    c.reset()
    x = np.zeros(16)
    with pytest.raises(ScenarioError, match="yaw"):
        c.step(x, [0.0, 0.0, -1.0], yaw=math.inf)


def test_the_yaw_flight_is_a_quarter_turn_at_its_time():
    sp = SETPOINTS["yaw"]
    assert sp.yaw is not None
    assert sp.yaw(YAW_STEP_TIME - 1e-9) == 0.0
    assert sp.yaw(YAW_STEP_TIME) == YAW_STEP == 0.5 * math.pi
    assert all(np.array_equal(a, np.zeros(3)) for a in sp.reference(2.0))  # the hover point


@pytest.mark.parametrize(("psi", "psi_c", "sign"), [(170.0, -170.0, 1.0), (-170.0, 170.0, -1.0)])
def test_the_cascade_turns_the_short_way_across_180_degrees(psi, psi_c, sign):
    """Yawed 170 deg right and asked -170 deg: the 20 deg to the right, not 340 to the left
    (a positive rpfc yaw moment is a negative FLU torque z)."""
    from rpfc.crazyflie.dynamics import crazyflie_hover_state

    v = vehicle("cf21B_500")
    c = MixerController(v, "rpfc")
    c.reset()
    x = crazyflie_hover_state(v, np.array([0.0, 0.0, -1.0]))
    x[8] = math.radians(psi)
    out = c.step(x, [0.0, 0.0, -1.0], yaw=math.radians(psi_c))
    assert sign * out.moments[2] < 0.0
