"""RPFC: step law vs closed form and an independent eq. 48, RPFC = PFC on the
nominal plant, and rejection of a matched constant input disturbance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

from rpfc import (
    PFC,
    RPFC,
    SIGMA_REFERENCES,
    DesignError,
    DiscreteModel,
    RPFCState,
    closed_loop,
    paper_switching_matrix,
    rpfc_initial_state,
    rpfc_step,
)
from strategies import rpfc_problems

I3, Z3 = np.eye(3), np.zeros((3, 3))


def paper_translational() -> DiscreteModel:
    """ZOH of A = [[0, I], [0, 0]], B = [[0], [I/M]], C = [I 0], M = 0.5 kg, dt = 0.01 s."""
    A = np.block([[Z3, I3], [Z3, Z3]])
    B = np.vstack([Z3, I3 / 0.5])
    return DiscreteModel.from_continuous(A, B, np.hstack([I3, Z3]), 0.01)


TABLE2 = {
    "coincidence_points": (80, 90, 150),
    "time_constant": 0.2,
    "switching_matrix": np.hstack([I3, 10 * I3]),
    "sigma_coincidence_points": (100, 110, 200),
    "sigma_time_constant": 0.5,
}


def basis_by_sums(M, A, B, points, dt):
    m = B.shape[1]
    r, N = M.shape[0], len(points)
    out = np.zeros((N * r, N * m))
    for jj, i in enumerate(points):
        for p in range(N):
            acc = np.zeros((r, m))
            for j in range(i):
                acc += (
                    M
                    @ np.linalg.matrix_power(A, i - 1 - j)
                    @ B
                    * (1.0 if p == 0 else (j * dt) ** p)
                )
            out[jj * r : (jj + 1) * r, p * m : (p + 1) * m] = acc
    return out


def sigma_c(reading, points, dt, Ts):
    """c_j (docs/readings.md): gamma nu = c_j sigma(k)."""
    lam = np.array([1.0 - np.exp(-i * dt / Ts) for i in points])
    return {"decay": -lam, "printed": -(1.0 + lam), "zero": -np.ones_like(lam)}[reading]


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(rpfc_problems())
def test_rpfc_step_equals_Fe_and_independent_eq48(problem):
    A, B, C, S, dt, points, T, spoints, Ts, reading, rng = problem
    n, m = B.shape
    model = DiscreteModel(A, B, C, dt)
    try:
        c = RPFC(model, points, T, S, spoints, Ts, reading, warn_unstable=False)
    except DesignError:
        assume(False)
    assume(c.design.pfc.beta_condition < 1e8 and c.design.gamma_condition < 1e8)
    Fe = closed_loop(c).Fe
    gamma_ref = basis_by_sums(S, A, B, spoints, dt)
    cj = sigma_c(reading, spoints, dt, Ts)
    x = rng.normal(size=n)
    c.reset(x)
    np.testing.assert_allclose(c.z, S @ x, rtol=1e-12, atol=1e-12)
    for _ in range(4):
        z = c.z.copy()  # z(k), the value this step uses
        u = c.step(x, np.zeros(m))
        xz = np.concatenate([x, z])
        scale = 1e-9 * max(1.0, np.abs(Fe).sum() * np.abs(xz).max())
        np.testing.assert_allclose(np.concatenate([c.u0, c.u1]), Fe @ xz, rtol=0, atol=scale)
        np.testing.assert_allclose(u, c.u0 + c.u1, rtol=1e-15, atol=1e-15)
        # Independent eq. 25 and eq. 48: sigma = S x - z; u1 = I_u gamma^-1 [c_j sigma]_j.
        sigma = S @ x - z
        np.testing.assert_allclose(
            c.sigma, sigma, rtol=0, atol=1e-13 * max(1.0, np.abs(S).sum() * np.abs(xz).max())
        )
        nu = np.linalg.solve(gamma_ref, np.concatenate([cjj * sigma for cjj in cj]))
        np.testing.assert_allclose(c.u1, nu[:m], rtol=0, atol=scale)
        # Independent eq. 37: z(k+1) = z(k) + S [(A - I) x(k) + B u0(k)].
        z_next = z + S @ ((A - np.eye(n)) @ x + B @ c.u0)
        z_scale = np.abs(z).max() + np.abs(S).sum() * (
            np.abs(A - np.eye(n)).sum() * np.abs(x).max() + np.abs(B).sum() * np.abs(c.u0).max()
        )
        np.testing.assert_allclose(c.z, z_next, rtol=0, atol=1e-13 * max(1.0, z_scale))
        # A disturbed plant, so sigma leaves 0 and the u1 law is exercised.
        x = A @ x + B @ u + B @ rng.normal(size=m)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(rpfc_problems())
def test_rpfc_u0_is_exactly_the_pfc_law(problem):
    A, B, C, S, dt, points, T, spoints, Ts, reading, rng = problem
    n, m = B.shape
    model = DiscreteModel(A, B, C, dt)
    try:
        r = RPFC(model, points, T, S, spoints, Ts, reading, warn_unstable=False)
        p = PFC(model, points, T, warn_unstable=False)
        p.reset()
    except DesignError:
        assume(False)
    x, yc = rng.normal(size=n), rng.normal(size=m)
    r.reset(x)
    r.step(x, yc)
    np.testing.assert_array_equal(r.u0, p.step(x, yc))
    np.testing.assert_array_equal(r.Kx, p.Kx)
    np.testing.assert_array_equal(r.Kc, p.Kc)


def _command(k: int) -> np.ndarray:
    t = 0.01 * k
    return np.array(
        [2.5 * np.sin(2 * np.pi * t / 10), 2.5 * (1 - np.cos(2 * np.pi * t / 10)), -2.0]
    )


@pytest.mark.parametrize("reading", SIGMA_REFERENCES)
def test_rpfc_equals_pfc_on_the_nominal_plant(reading):
    model = paper_translational()
    r = RPFC(model, **TABLE2, sigma_reference=reading)
    p = PFC(model, TABLE2["coincidence_points"], TABLE2["time_constant"])
    p.reset()
    x0 = np.array([0.1, -0.2, 0.3, 0.0, 0.05, -0.1])
    xr, xp = x0.copy(), x0.copy()
    r.reset(x0)
    worst = np.zeros(4)  # the largest |sigma|, |u1|, |ur - up|, |xr - xp| over the steps
    for k in range(1000):
        yc = _command(k)
        ur, up = r.step(xr, yc), p.step(xp, yc)
        xr = model.A @ xr + model.B @ ur
        xp = model.A @ xp + model.B @ up
        step = (
            np.abs(r.sigma).max(),
            np.abs(r.u1).max(),
            np.abs(ur - up).max(),
            np.abs(xr - xp).max(),
        )
        np.maximum(worst, step, out=worst)
    assert worst[0] <= 1e-12
    assert worst[1] <= 1e-12
    assert worst[2] <= 1e-10
    assert worst[3] <= 1e-10


@pytest.mark.parametrize("reading", SIGMA_REFERENCES)
def test_rpfc_rejects_a_matched_constant_disturbance(reading):
    """x+ = A x + B (u + d). Horizon 20 s (2000 samples); tolerance 1e-9 absolute.

    The error dynamics are those of the RPFC closed loop, whose spectral radius on this
    model is at most ~0.984 (test_stability), so after 2000 samples the initial error
    (order 1) has shrunk by 0.984^2000 ~ 1e-14; 1e-9 leaves a wide margin for rounding.
    """
    model = paper_translational()
    d = np.array([0.5, -0.3, 0.2])  # N, matched (enters with u)
    r = RPFC(model, **TABLE2, sigma_reference=reading)
    p = PFC(model, TABLE2["coincidence_points"], TABLE2["time_constant"])
    p.reset()
    x = np.zeros(6)  # disturbed RPFC loop
    x_nom = np.zeros(6)  # undisturbed PFC loop (the nominal response)
    x_pfc = np.zeros(6)  # disturbed PFC loop, to show the disturbance does matter
    r.reset(x)
    steps = 2000
    for k in range(steps):
        yc = _command(k)
        u = r.step(x, yc)
        u_nom = p.step(x_nom, yc)
        u_pfc = p.step(x_pfc, yc)
        x = model.A @ x + model.B @ (u + d)
        x_nom = model.A @ x_nom + model.B @ u_nom
        x_pfc = model.A @ x_pfc + model.B @ (u_pfc + d)
        if k == 100:
            # Not trivially converged: early on the disturbance is visible.
            assert np.max(np.abs(r.u1 + d)) > 1e-3
    np.testing.assert_allclose(r.u1, -d, rtol=0, atol=1e-9)
    np.testing.assert_allclose(model.C @ x, model.C @ x_nom, rtol=0, atol=1e-9)
    np.testing.assert_allclose(x, x_nom, rtol=0, atol=1e-9)
    # PFC alone keeps a steady deviation from the nominal response.
    assert np.max(np.abs(model.C @ x_pfc - model.C @ x_nom)) > 1e-3


def test_reset_state_and_functional_core():
    model = paper_translational()
    S = paper_switching_matrix(3)
    r = RPFC(model, **TABLE2, sigma_reference="zero")
    x0 = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    r.reset(x0)
    np.testing.assert_allclose(r.z, [1.0 + 1.0, 2.0 + 2.0, 3.0 + 3.0], rtol=1e-15)
    np.testing.assert_array_equal(r.u0, np.zeros(3))
    np.testing.assert_array_equal(r.u1, np.zeros(3))
    np.testing.assert_array_equal(r.sigma, np.zeros(3))
    st0 = rpfc_initial_state(r.design, x0)
    assert isinstance(st0, RPFCState)
    np.testing.assert_allclose(st0.z, S @ x0, rtol=1e-15)
    # The class is a thin wrapper: the pure function gives the same u and next state.
    x, yc = x0 + 0.01, np.array([0.5, 0.0, -1.0])
    u_fun, st1 = rpfc_step(r.design, st0, x, yc)
    u_obj = r.step(x, yc)
    np.testing.assert_array_equal(u_fun, u_obj)
    np.testing.assert_array_equal(st1.z, r.z)
    np.testing.assert_array_equal(st1.sigma, r.sigma)
    # The input state is not mutated (pure function).
    np.testing.assert_allclose(st0.z, S @ x0, rtol=1e-15)
    r2 = RPFC.from_design(r.design)
    r2.reset(x0)
    np.testing.assert_array_equal(r2.step(x, yc), u_obj)
    assert "sigma_reference='zero'" in repr(r)
