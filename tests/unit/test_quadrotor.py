"""Quadrotor plant: dynamics, frames, integrators and the linear models."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from rpfc import QuadrotorParams, ScenarioError
from rpfc.quadrotor import (
    euler_rates,
    euler_step,
    hover_state,
    quadrotor_derivative,
    rk4_step,
    rotation_body_to_inertial,
    rotational_model,
    translational_model,
)

PAR = QuadrotorParams()
P = PAR.as_vector()
angles = st.floats(-1.2, 1.2)


@given(angles, angles, angles)
def test_rotation_matches_scipy_zyx(phi, theta, psi):
    expected = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
    assert_allclose(rotation_body_to_inertial(phi, theta, psi), expected, atol=1e-12)


@given(angles, angles, angles, st.lists(st.floats(-3, 3), min_size=3, max_size=3))
@settings(max_examples=50)
def test_euler_rates_consistent_with_rotation_kinematics(phi, theta, psi, om):
    # d/dt R(eta) = R(eta) [Om]x  ->  finite differences of R along eta_dot = R_r Om
    om = np.array(om)
    eta_dot = euler_rates(phi, theta, om)
    h = 1e-6
    eta = np.array([phi, theta, psi])
    Rp = rotation_body_to_inertial(*(eta + h * eta_dot))
    Rm = rotation_body_to_inertial(*(eta - h * eta_dot))
    Rdot = (Rp - Rm) / (2 * h)
    skew = rotation_body_to_inertial(*eta).T @ Rdot
    assert_allclose([skew[2, 1], skew[0, 2], skew[1, 0]], om, atol=1e-5)


def test_hover_is_an_equilibrium_and_hover_speed_closed_form():
    x = hover_state(PAR)
    assert x[12] == pytest.approx(math.sqrt(0.5 * 9.80665 / (4 * 5e-6)))
    assert x[12] ** 2 == pytest.approx(245166.25)
    w = np.concatenate([x[12:], np.zeros(9)])
    assert_allclose(quadrotor_derivative(x, w, P), 0.0, atol=1e-12)


def test_free_fall_accelerates_at_g_down():
    x = np.zeros(16)
    dx = quadrotor_derivative(x, np.zeros(13), P)
    assert_allclose(dx[3:6], [0.0, 0.0, 9.80665])


@given(angles, angles, angles, st.lists(st.floats(-2, 2), min_size=3, max_size=3))
@settings(max_examples=40)
def test_body_disturbance_force_is_rotated_to_inertial(phi, theta, psi, f):
    x = np.zeros(16)
    x[6:9] = [phi, theta, psi]
    w = np.zeros(13)
    w[4:7] = f
    dx = quadrotor_derivative(x, w, P)
    R = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
    assert_allclose(dx[3:6], [0, 0, 9.80665] + R @ np.array(f) / PAR.mass, atol=1e-12)


@given(
    st.lists(st.floats(-5, 5), min_size=3, max_size=3),
    st.lists(st.floats(0, 800), min_size=4, max_size=4),
    st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3),
)
@settings(max_examples=40)
def test_euler_equation_and_rotor_moments(om, rotors, md):
    x = np.zeros(16)
    x[9:12] = om
    x[12:16] = rotors
    w = np.zeros(13)
    w[0:4] = rotors
    w[7:10] = md
    J = np.diag(PAR.inertia)
    o2 = np.array(rotors) ** 2
    L, CL, CD = PAR.arm_length, PAR.lift_coefficient, PAR.drag_coefficient
    Mp = np.array(
        [L * CL * (o2[3] - o2[1]), L * CL * (o2[0] - o2[2]), CD * (o2[0] - o2[1] + o2[2] - o2[3])]
    )
    om = np.array(om)
    expected = np.linalg.solve(J, -np.cross(om, J @ om) + Mp + np.array(md))
    assert_allclose(quadrotor_derivative(x, w, P)[9:12], expected, rtol=1e-10, atol=1e-10)


def test_rotor_lag_rk4_matches_its_closed_form():
    # for x' = (c - x)/tau, one RK4 step multiplies the error by R(h) = sum_{j<=4} (-h)^j / j!
    x = np.zeros(16)
    w = np.zeros(13)
    w[0:4] = 100.0
    dt = 0.01
    for _ in range(10):
        x = rk4_step(quadrotor_derivative, x, w, P, dt)
    h = dt / PAR.rotor_time_constant
    R = 1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24
    assert_allclose(x[12:16], 100.0 * (1 - R**10), rtol=1e-12)
    # ... which is within 3e-5 of the exact exponential lag at h = 0.5
    assert_allclose(x[12:16], 100.0 * (1 - math.exp(-10 * h)), rtol=3e-5)


@pytest.mark.parametrize(("step", "order"), [(rk4_step, 4), (euler_step, 1)])
def test_integrator_convergence_order(step, order):
    def f(x, w, p):  # harmonic oscillator
        return np.array([x[1], -x[0]])

    errors = []
    for n in (20, 40):
        dt = 1.0 / n
        x = np.array([1.0, 0.0])
        for _ in range(n):
            x = step(f, x, np.zeros(0), np.zeros(0), dt)
        errors.append(abs(x[0] - math.cos(1.0)))
    assert math.log2(errors[0] / errors[1]) == pytest.approx(order, abs=0.2)


def test_linear_models_are_zoh_of_double_integrators():
    dt = 0.01
    mt = translational_model(PAR, dt)
    mr = rotational_model(PAR, dt)
    I3 = np.eye(3)
    Ad = np.block([[I3, dt * I3], [0 * I3, I3]])
    assert_allclose(mt.A, Ad, atol=1e-15)
    assert_allclose(mt.B, np.vstack([dt**2 / 2 * I3, dt * I3]) / PAR.mass, rtol=1e-12)
    Jinv = np.diag(1 / np.array(PAR.inertia))
    assert_allclose(mr.B, np.vstack([dt**2 / 2 * Jinv, dt * Jinv]), rtol=1e-12)
    # and against the matrix exponential of the augmented system
    M = np.zeros((9, 9))
    M[0:3, 3:6] = I3
    M[3:6, 6:9] = Jinv
    E = scipy.linalg.expm(M * dt)
    assert_allclose(mr.B, E[0:6, 6:9], rtol=1e-12)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("mass", -1.0, "vehicle.mass must be positive"),
        (
            "inertia",
            (1.0, 2.0),
            r"vehicle.inertia must have 3 entries \(a list of 3 positive numbers\)",
        ),
        ("gravity", float("nan"), "vehicle.gravity must be a finite number"),
        ("lift_coefficient", "x", "vehicle.lift_coefficient must be a number"),
    ],
)
def test_params_validation(field, value, match):
    with pytest.raises(ScenarioError, match=match):
        QuadrotorParams(**{field: value})


def test_params_scaled():
    p = PAR.scaled(mass=1.2, inertia=0.8)
    assert p.mass == pytest.approx(0.6)
    assert p.inertia == pytest.approx((0.0064, 0.0072, 0.012))
    with pytest.raises(ScenarioError, match="unknown vehicle parameter 'masss'"):
        PAR.scaled(masss=1.0)
