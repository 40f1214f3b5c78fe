"""PFC design and step: closed-form gains, an independent eq. 21, N = 1 by hand."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from rpfc import PFC, DesignError, DiscreteModel, PFCState, design_pfc, pfc_step


def reference_mu(A, B, C, dt, points, T, x, yc):
    """Eq. 21 computed from scratch: beta by direct sums, mu = solve(beta, r - free x + [y...])."""
    n, m = B.shape
    N = len(points)
    beta = np.zeros((N * m, N * m))
    free = np.zeros((N * m, n))
    for jj, i in enumerate(points):
        for p in range(N):
            acc = np.zeros((m, m))
            for j in range(i):
                acc += (
                    C
                    @ np.linalg.matrix_power(A, i - 1 - j)
                    @ B
                    * (1.0 if p == 0 else (j * dt) ** p)
                )
            beta[jj * m : (jj + 1) * m, p * m : (p + 1) * m] = acc
        free[jj * m : (jj + 1) * m] = C @ np.linalg.matrix_power(A, i)
    y = C @ x
    lam = [1.0 - np.exp(-i * dt / T) for i in points]
    r = np.concatenate([(yc - y) * lam_j for lam_j in lam])
    return np.linalg.solve(beta, r - free @ x + np.tile(y, N)), beta


@st.composite
def plants(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(2, 5))
    m = draw(st.integers(1, 2))
    N = draw(st.integers(1, 3))
    points = sorted(draw(st.lists(st.integers(1, 25), min_size=N, max_size=N, unique=True)))
    dt = draw(st.sampled_from([0.01, 0.05, 0.1]))
    T = draw(st.floats(0.02, 2.0))
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= rng.uniform(0.3, 1.05) / max(np.max(np.abs(np.linalg.eigvals(A))), 1e-9)
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(m, n))
    return A, B, C, dt, tuple(points), T, rng


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(plants())
def test_pfc_step_equals_linear_law_and_independent_eq21(plant):
    A, B, C, dt, points, T, rng = plant
    n, m = B.shape
    model = DiscreteModel(A, B, C, dt)
    try:
        d = design_pfc(model, points, T, warn_unstable=False)
    except DesignError:
        assume(False)
    assume(d.beta_condition < 1e8)
    for _ in range(3):
        x = rng.normal(size=n)
        yc = rng.normal(size=m)
        u, state = pfc_step(d, None, x, yc)
        assert isinstance(state, PFCState)
        mu_ref, _ = reference_mu(A, B, C, dt, points, T, x, yc)
        u_lin = d.Kx @ x + d.Kc @ yc
        scale = 1e-9 * max(1.0, np.abs(d.Kx).sum() * np.abs(x).max() + np.abs(d.Kc).sum())
        np.testing.assert_allclose(u, u_lin, rtol=0, atol=scale)
        np.testing.assert_allclose(u, mu_ref[:m], rtol=0, atol=scale)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(plants())
def test_pfc_meets_the_reference_at_the_coincidence_points(plant):
    # The defining property (eq. 19): the full predicted polynomial input makes the
    # predicted output equal y + (yc - y) lambda(i_j) at every coincidence point.
    A, B, C, dt, points, T, rng = plant
    n, m = B.shape
    try:
        d = design_pfc(DiscreteModel(A, B, C, dt), points, T, warn_unstable=False)
    except DesignError:
        assume(False)
    assume(d.beta_condition < 1e8)
    x0, yc = rng.normal(size=n), rng.normal(size=m)
    mu = d.beta_inv @ (
        np.concatenate([(yc - C @ x0) * lam for lam in d.lam])
        - d.free_response @ x0
        + np.tile(C @ x0, len(points))
    )
    np.testing.assert_allclose(pfc_step(d, None, x0, yc)[0], mu[:m], rtol=1e-10, atol=1e-10)
    x = x0.copy()
    y0 = C @ x0
    for j in range(max(points)):
        u = sum(mu[p * m : (p + 1) * m] * ((j * dt) ** p if p else 1.0) for p in range(len(points)))
        x = A @ x + B @ u
        if j + 1 in points:
            target = y0 + (yc - y0) * (1 - np.exp(-(j + 1) * dt / T))
            tol = 1e-7 * max(1.0, np.abs(mu).max())
            np.testing.assert_allclose(C @ x, target, rtol=0, atol=tol)


# ------------------------------------------------------------ N = 1 by hand


def one_point_law_scalar(a, b, dt, h, T, x, yc):
    """Classic one-point PFC for x+ = a x + b u, y = x, derived by hand.

    y^(k+h) = a^h x + beta0(h) u with beta0(h) = b sum_{j<h} a^j = b (1 - a^h)/(1 - a)
    (= b h if a = 1). Setting it equal to x + (yc - x) lambda, lambda = 1 - exp(-h dt/T):
    u = [(1 - lambda - a^h) x + lambda yc] / beta0(h).
    """
    lam = 1.0 - np.exp(-h * dt / T)
    beta0 = b * h if a == 1.0 else b * (1.0 - a**h) / (1.0 - a)
    return ((np.exp(-h * dt / T) - a**h) * x + lam * yc) / beta0


@pytest.mark.parametrize(
    ("a", "b", "h", "T"),
    [
        (0.9, 0.5, 1, 0.3),
        (0.9, 0.5, 7, 0.3),
        (0.98, 2.0, 30, 1.0),
        (1.0, 0.1, 12, 0.2),
        (1.1, 1.0, 4, 0.5),
    ],
)
def test_one_point_pfc_first_order_plant_by_hand(a, b, h, T):
    dt = 0.05
    model = DiscreteModel([[a]], [[b]], [[1.0]], dt)
    c = PFC(model, (h,), T, warn_unstable=False)
    c.reset([0.0])
    for x in (-2.0, 0.0, 0.3, 5.0):
        for yc in (-1.0, 0.0, 2.5):
            u = c.step([x], [yc])
            assert u.shape == (1,)
            assert u[0] == pytest.approx(
                one_point_law_scalar(a, b, dt, h, T, x, yc), rel=1e-12, abs=1e-12
            )
    # The gains are the coefficients of x and yc in the hand-derived law.
    beta0 = b * h if a == 1.0 else b * (1.0 - a**h) / (1.0 - a)
    assert c.Kx[0, 0] == pytest.approx((np.exp(-h * dt / T) - a**h) / beta0, rel=1e-12)
    assert c.Kc[0, 0] == pytest.approx((1.0 - np.exp(-h * dt / T)) / beta0, rel=1e-12)


def test_one_point_pfc_mimo_by_hand():
    # u = beta0(h)^-1 [ (yc - Cx) lambda(h) + Cx - C A^h x ],  beta0(h) = sum_{j<h} C A^j B.
    rng = np.random.default_rng(11)
    A = 0.4 * rng.normal(size=(4, 4))
    B = rng.normal(size=(4, 2))
    C = rng.normal(size=(2, 4))
    dt, h, T = 0.1, 6, 0.4
    model = DiscreteModel(A, B, C, dt)
    beta0 = sum(C @ np.linalg.matrix_power(A, j) @ B for j in range(h))
    lam = 1.0 - np.exp(-h * dt / T)
    Ah = np.linalg.matrix_power(A, h)
    c = PFC(model, [h], T, warn_unstable=False)
    c.reset()
    for _ in range(5):
        x, yc = rng.normal(size=4), rng.normal(size=2)
        u_ref = np.linalg.solve(beta0, (yc - C @ x) * lam + C @ x - C @ Ah @ x)
        np.testing.assert_allclose(c.step(x, yc), u_ref, rtol=1e-11, atol=1e-12)


def test_one_point_on_first_order_plant_is_exact_tracking_of_the_reference():
    # With h = 1 on x+ = a x + b u the next output IS the reference point: y(k+1) =
    # y(k) + (yc - y(k)) lambda(1), so the error decays as exp(-dt/T) per step.
    a, b, dt, T = 0.8, 0.4, 0.1, 0.5
    model = DiscreteModel([[a]], [[b]], [[1.0]], dt)
    c = PFC(model, (1,), T)
    c.reset()
    x, yc = np.array([0.0]), np.array([1.0])
    for k in range(1, 30):
        x = model.A @ x + model.B @ c.step(x, yc)
        assert x[0] == pytest.approx(1.0 - np.exp(-k * dt / T), rel=1e-12)


def test_pfc_step_tracks_a_constant_command_without_offset():
    # Double integrator, paper parameters: the loop has a type-1 structure, so y -> yc.
    model = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    c = PFC(model, (80, 90, 150), 0.2)
    c.reset()
    # Static gain from yc to y: (C (I - A - B Kx)^-1 B Kc) = 1 computed independently.
    G = model.C @ np.linalg.solve(np.eye(2) - model.A - model.B @ c.Kx, model.B @ c.Kc)
    assert G[0, 0] == pytest.approx(1.0, rel=1e-9)
    x = np.zeros(2)
    for _ in range(3000):
        x = model.A @ x + model.B @ c.step(x, [1.0])
    assert x[0] == pytest.approx(1.0, abs=1e-9)


def test_pfc_wrapper_attributes_and_from_design():
    model = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    c = PFC(model, (80, 90, 150), 0.2)
    c.reset()
    assert c.model is model
    assert c.Kx is c.design.Kx
    assert c.Kc is c.design.Kc
    assert c.Kx.shape == (1, 2)
    assert c.Kc.shape == (1, 1)
    c2 = PFC.from_design(c.design)
    c2.reset()
    x, yc = np.array([0.3, -0.1]), np.array([1.0])
    np.testing.assert_array_equal(c2.step(x, yc), c.step(x, yc))
    assert "coincidence_points=(80, 90, 150)" in repr(c)
    with pytest.raises(ValueError, match="read-only"):
        c.design.Kx[0, 0] = 1.0


def test_pfc_basis_functions_option_is_a_count_check():
    model = DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01)
    d = design_pfc(model, (80, 90, 150), 0.2, basis_functions=3)
    assert d.beta.shape == (3, 3)
    d2 = design_pfc(model, (40, 80, 120, 160), 0.2)
    assert d2.beta.shape == (4, 4)
