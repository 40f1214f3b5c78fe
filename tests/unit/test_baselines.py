"""Baselines on cases with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import rpfc
from rpfc.baselines import design_ismc, design_mpc, design_pid, lq_weight_like, pid_gains_like
from rpfc.report.compare import chattering
from rpfc.sim.scenario import ControllerSpec, SimulationSettings

PAR = rpfc.QuadrotorParams()
MT = rpfc.quadrotor.translational_model(PAR, 0.01)
PFC_T = rpfc.design_pfc(MT, (80, 90, 150), 0.2)

pytest.importorskip("osqp")


def test_unconstrained_mpc_equals_the_lq_gain():
    d = design_mpc(MT, horizon=15, R=0.05, eps=1e-10)
    Q = MT.C.T @ MT.C + 1e-9 * np.eye(6)
    R = 0.05 * np.eye(3)
    P = scipy.linalg.solve_discrete_are(MT.A, MT.B, Q, R)
    K = np.linalg.solve(R + MT.B.T @ P @ MT.B, MT.B.T @ P @ MT.A)
    st = d.initial_state(np.zeros(6))
    rng = np.random.default_rng(3)
    for _ in range(10):
        x, yc = rng.normal(size=6), rng.normal(size=3)
        u, st = d.step(st, x, yc)
        xs = np.concatenate([yc, np.zeros(3)])  # the double integrator rests at yc, u = 0
        np.testing.assert_allclose(u, -K @ (x - xs), atol=1e-6)
        assert st.status == "solved"


def test_mpc_respects_active_input_bounds():
    d = design_mpc(MT, horizon=10, R=0.05, u_min=-1.0, u_max=1.0)
    st = d.initial_state(np.zeros(6))
    u, st = d.step(st, np.zeros(6), np.array([5.0, -5.0, 0.0]))
    assert np.all(np.abs(u) <= 1.0 + 1e-4)
    assert u[0] == pytest.approx(1.0, abs=1e-3)
    assert u[1] == pytest.approx(-1.0, abs=1e-3)


def test_mpc_tuning_rule_matches_the_pfc_speed():
    rho = lq_weight_like(PFC_T)
    Q = MT.C.T @ MT.C + 1e-9 * np.eye(6)
    P = scipy.linalg.solve_discrete_are(MT.A, MT.B, Q, rho * np.eye(3))
    K = np.linalg.solve(rho * np.eye(3) + MT.B.T @ P @ MT.B, MT.B.T @ P @ MT.A)
    lq = np.max(np.abs(np.linalg.eigvals(MT.A - MT.B @ K)))
    pfc = np.max(np.abs(np.linalg.eigvals(MT.A + MT.B @ PFC_T.Kx)))
    assert lq == pytest.approx(pfc, abs=1e-9)


def test_pid_rule_is_the_pfc_pd_plus_a_slow_integral():
    Kp, Ki, Kd, Tf = pid_gains_like(PFC_T)
    rho = np.max(np.abs(np.linalg.eigvals(MT.A + MT.B @ PFC_T.Kx)))
    omega = -math.log(rho) / 0.01
    np.testing.assert_allclose(Kp, -np.diag(PFC_T.Kx[:, :3]))
    np.testing.assert_allclose(Kd, -np.diag(PFC_T.Kx[:, 3:]))
    np.testing.assert_allclose(Ki, Kp * omega / 10)
    np.testing.assert_allclose(Tf, 0.1 / omega)


def _linear_loop(design, d, steps, yc):
    x = np.zeros(6)
    st = rpfc.control.law.initial_state(design, x)
    for _ in range(steps):
        u, st = rpfc.control.law.law_step(design, st, x, yc)
        x = MT.A @ x + MT.B @ (u + d)
    return x


def test_pid_has_no_steady_state_error_under_a_constant_disturbance():
    d = np.array([0.5, -0.3, 0.2])  # N, matched input disturbance
    yc = np.array([1.0, -2.0, 0.5])
    pid = design_pid(MT, like=PFC_T)
    x = _linear_loop(pid, d, 6000, yc)
    np.testing.assert_allclose(x[:3], yc, atol=1e-6)
    np.testing.assert_allclose(x[3:], 0.0, atol=1e-6)
    # the same disturbance leaves PFC (no integral action) with an offset: d / (M K)-like
    x_pfc = _linear_loop(PFC_T, d, 6000, yc)
    assert np.abs(x_pfc[:3] - yc).min() > 1e-2


def test_pid_anti_windup_limits_the_integral_while_saturated():
    pid = design_pid(MT, like=PFC_T, u_min=-0.1, u_max=0.1)
    st = pid.initial_state(np.zeros(6))
    for _ in range(500):
        u, st = pid.step(st, np.zeros(6), np.array([10.0, 0.0, 0.0]))
    assert u[0] == pytest.approx(0.1)
    # conditional integration: the integral stops growing once the output saturates
    assert abs(st.integral[0]) < 0.1 + pid.Ki[0] * 0.01 * 10.0


def _short(kind: str, seconds: float = 20.0) -> rpfc.FlightResult:
    s = rpfc.paper_scenario("rpfc", 2)
    s = s.replace(
        simulation=SimulationSettings(duration=seconds), controller=ControllerSpec(kind=kind)
    )
    return rpfc.simulate(s, engine="python")


@pytest.mark.integration  # three whole flights on the Python engine
def test_sign_ismc_chatters_and_the_boundary_layer_and_rpfc_do_not():
    rp, sign, bl = _short("rpfc"), _short("ismc"), _short("ismc-bl")
    for r in (rp, sign, bl):
        assert r.ok
    c_rp, c_sign, c_bl = (chattering(r)["rotor"] for r in (rp, sign, bl))
    assert c_sign > 20 * c_rp
    assert c_bl < c_sign / 5
    # ISMC rejects the matched disturbance like RPFC (positions within 5 %)
    for key in ("x", "y"):
        assert sign.ise[key] == pytest.approx(rp.ise[key], rel=0.05)


def test_ismc_reaching_law_on_the_model():
    d = design_ismc(PFC_T, rpfc.paper_switching_matrix(), reaching_rate=2.0, switching_gain=1.0)
    x = np.zeros(6)
    st = d.initial_state(x)
    dist = np.array([0.05, 0.0, 0.0])
    sig = []
    for _ in range(3000):
        u, st = d.step(st, x, np.zeros(3))
        x = MT.A @ x + MT.B @ (u + dist)
        sig.append(st.sigma)
    sig = np.array(sig)
    # with eps dt > |S B d| the switching function stays in a band of a few eps dt
    assert np.abs(sig[1000:]).max() < 3 * 1.0 * 0.01


def test_baseline_errors():
    with pytest.raises(rpfc.DesignError, match="horizon must be a positive integer"):
        design_mpc(MT, horizon=0)
    with pytest.raises(rpfc.DesignError, match="u_min must be below u_max"):
        design_mpc(MT, u_min=1.0, u_max=-1.0)
    with pytest.raises(rpfc.DesignError, match="reaching_rate"):
        design_ismc(PFC_T, rpfc.paper_switching_matrix(), 1000.0, 1.0)
    with pytest.raises(rpfc.DesignError, match="give Kp, Ki, Kd and Tf"):
        design_pid(MT)
