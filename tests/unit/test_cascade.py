"""Flight-control cascade stages alone."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from rpfc import QuadrotorParams, design_pfc, design_rpfc
from rpfc.control.hypersurface import paper_switching_matrix
from rpfc.quadrotor import (
    attitude_command,
    hover_state,
    mixer,
    rotation_body_to_inertial,
    rotational_model,
    rotor_forces,
    translational_model,
)
from rpfc.quadrotor.cascade import (
    FlightController,
    FlightControllerDesign,
    flight_control_initial_state,
    flight_control_step,
    split_state,
)

PAR = QuadrotorParams()
P = PAR.as_vector()


@given(st.lists(st.floats(50.0, 900.0), min_size=4, max_size=4))
@settings(max_examples=100)
def test_mixer_is_exact_inverse_of_rotor_map(speeds):
    thrust, moment = rotor_forces(speeds, P)
    omega, clipped = mixer(thrust, moment, P)
    assert not clipped
    assert_allclose(omega, speeds, rtol=1e-9, atol=1e-6)


@given(st.floats(1.0, 20.0), st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3))
@settings(max_examples=100)
def test_rotor_map_of_mixer_output_reproduces_command(Fz, M):
    omega, clipped = mixer(Fz, np.array(M), P)
    thrust, moment = rotor_forces(omega, P)
    if not clipped:
        assert thrust == pytest.approx(Fz, rel=1e-12)
        assert_allclose(moment, M, atol=1e-12)


def test_mixer_clips_and_flags_negative_squares():
    omega, clipped = mixer(0.1, np.array([0.0, 0.5, 0.0]), P)
    assert clipped
    assert omega[2] == 0.0
    assert np.all(omega >= 0)


def test_mixer_rotor_pattern_matches_eq_86_89():
    # a positive pitch moment speeds up rotor 1 (front) and slows rotor 3 (rear)
    omega, _ = mixer(PAR.mass * PAR.gravity, np.array([0.0, 0.01, 0.0]), P)
    assert omega[0] > omega[1] > omega[2]
    assert omega[1] == pytest.approx(omega[3])
    # a positive roll moment speeds up rotor 4 (left) and slows rotor 2 (right)
    omega, _ = mixer(PAR.mass * PAR.gravity, np.array([0.01, 0.0, 0.0]), P)
    assert omega[3] > omega[0] > omega[1]
    assert omega[0] == pytest.approx(omega[2])
    # a positive yaw moment speeds up rotors 1 and 3
    omega, _ = mixer(PAR.mass * PAR.gravity, np.array([0.0, 0.0, 0.001]), P)
    assert omega[0] == pytest.approx(omega[2])
    assert omega[1] == pytest.approx(omega[3])
    assert omega[0] > omega[1]


@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3))
@settings(max_examples=100)
def test_attitude_command_tilts_thrust_onto_required_force(f_u):
    f_u = np.array(f_u)
    eta_c, Fz = attitude_command(f_u, P)
    f = f_u - PAR.mass * PAR.gravity * np.array([0, 0, 1.0])  # (76)
    assert Fz == pytest.approx(np.linalg.norm(f))
    assert eta_c[2] == 0.0
    R = rotation_body_to_inertial(*eta_c)
    # the thrust F_p = [0, 0, -Fz] rotated to the inertial frame gives f
    assert_allclose(R @ np.array([0.0, 0.0, -Fz]), f, atol=1e-9)


def test_attitude_command_at_hover():
    eta_c, Fz = attitude_command(np.zeros(3), P)
    assert_allclose(eta_c, 0.0)
    assert Fz == pytest.approx(0.5 * 9.80665)


def test_split_state_feeds_euler_rates_to_the_rotational_loop():
    x = np.zeros(16)
    x[6:9] = [0.2, -0.1, 0.3]
    x[9:12] = [0.1, 0.2, -0.3]
    x_t, x_r = split_state(x)
    phi, th = 0.2, -0.1
    Rr = np.array(
        [
            [1, math.sin(phi) * math.tan(th), math.cos(phi) * math.tan(th)],
            [0, math.cos(phi), -math.sin(phi)],
            [0, math.sin(phi) / math.cos(th), math.cos(phi) / math.cos(th)],
        ]
    )
    assert_allclose(x_r[3:], Rr @ x[9:12])
    assert_allclose(x_t, x[0:6])


def _design(kind: str) -> FlightControllerDesign:
    dt = 0.01
    mt, mr = translational_model(PAR, dt), rotational_model(PAR, dt)
    S = paper_switching_matrix()
    if kind == "pfc":
        return FlightControllerDesign(
            design_pfc(mt, (80, 90, 150), 0.2), design_pfc(mr, (15, 20, 100), 0.05), PAR
        )
    return FlightControllerDesign(
        design_rpfc(mt, (80, 90, 150), 0.2, S, (100, 110, 200), 0.5, "zero"),
        design_rpfc(mr, (15, 20, 100), 0.05, S, (15, 20, 100), 0.2, "zero"),
        PAR,
    )


@pytest.mark.parametrize("kind", ["pfc", "rpfc"])
def test_cascade_composes_the_stages(kind):
    design = _design(kind)
    x = hover_state(PAR)
    x[0:3] = [0.3, -0.2, 0.1]
    x[6:9] = [0.05, -0.02, 0.01]
    zeta_c = np.array([1.0, 0.5, -1.0])
    state = flight_control_initial_state(design, x)
    out, _ = flight_control_step(design, state, x, zeta_c)
    # recompute stage by stage with the independent pieces
    x_t, x_r = split_state(x)
    f_u = design.translational.Kx @ x_t + design.translational.Kc @ zeta_c
    assert_allclose(out.force, f_u, rtol=1e-10)  # sigma = 0 at reset, u1 = 0
    eta_c, Fz = attitude_command(f_u, P)
    assert_allclose(out.attitude_command, eta_c)
    M = design.rotational.Kx @ x_r + design.rotational.Kc @ eta_c
    assert_allclose(out.moment, M, rtol=1e-10)
    omega, _ = mixer(Fz, M, P)
    assert_allclose(out.rotor_command, omega)


def test_flight_controller_holds_hover():
    fc = FlightController(_design("rpfc"))
    x = hover_state(PAR)
    fc.reset(x)
    out = fc.step(x, np.zeros(3))
    assert_allclose(out.rotor_command, PAR.hover_speed, rtol=1e-12)
