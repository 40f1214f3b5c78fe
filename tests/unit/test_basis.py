"""beta and gamma against a direct evaluation of the prediction (eqs. 13-20, 41-47).

The reference is a plain simulation ``x(j+1) = A x(j) + B u(j)`` from ``x(0) = 0`` with the
basis-function input ``u(j) = (j dt)^p e_q``: the output ``M x(i)`` at coincidence point i is
then, by definition of the prediction, column ``p m + q`` of the block row of point i.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rpfc import DesignError, DiscreteModel, design_pfc, design_rpfc
from rpfc.control.basis import basis_matrix, markov_parameters, response_lambda


def predicted_by_simulation(M, A, B, points, dt):
    """Build the basis matrix column by column from simulated basis-function responses."""
    n, m = B.shape
    r = M.shape[0]
    N = len(points)
    out = np.zeros((N * r, N * m))
    for p in range(N):
        for q in range(m):
            x = np.zeros(n)
            outputs = {}
            for j in range(max(points)):
                u = np.zeros(m)
                u[q] = (j * dt) ** p if (j > 0 or p > 0) else 1.0  # 0^0 = 1
                x = A @ x + B @ u
                if j + 1 in points:
                    outputs[j + 1] = M @ x
            for jj, i in enumerate(points):
                out[jj * r : (jj + 1) * r, p * m + q] = outputs[i]
    return out


def free_by_simulation(M, A, x0, points):
    x = np.array(x0, dtype=float)
    rows = {}
    for j in range(1, max(points) + 1):
        x = A @ x
        if j in points:
            rows[j] = M @ x
    return np.concatenate([rows[i] for i in points])


def _double_integrator(dt=0.01):
    return DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], dt)


def test_scalar_integrator_closed_form():
    # x+ = x + b u, y = x: beta_p(i) = b sum_{l<i} (l dt)^p, whose sums are known in closed form.
    b, dt = 0.7, 0.1
    points = (2, 5, 9)
    beta = basis_matrix(np.eye(1), np.eye(1), b * np.eye(1), points, dt)
    for j, i in enumerate(points):
        assert beta[j, 0] == pytest.approx(b * i, rel=1e-14)
        assert beta[j, 1] == pytest.approx(b * dt * i * (i - 1) / 2, rel=1e-13)
        assert beta[j, 2] == pytest.approx(b * dt**2 * (i - 1) * i * (2 * i - 1) / 6, rel=1e-13)


def test_paper_translational_beta_and_gamma_by_simulation():
    I3, Z = np.eye(3), np.zeros((3, 3))
    model = DiscreteModel.from_continuous(
        np.block([[Z, I3], [Z, Z]]), np.vstack([Z, I3 / 0.5]), np.hstack([I3, Z]), 0.01
    )
    S = np.hstack([I3, 10 * I3])
    d = design_rpfc(model, (80, 90, 150), 0.2, S, (100, 110, 200), 0.5, "zero")
    beta_ref = predicted_by_simulation(model.C, model.A, model.B, (80, 90, 150), 0.01)
    gamma_ref = predicted_by_simulation(S, model.A, model.B, (100, 110, 200), 0.01)
    np.testing.assert_allclose(d.pfc.beta, beta_ref, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(d.gamma, gamma_ref, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(d.pfc.beta_inv @ beta_ref, np.eye(9), atol=1e-9)
    np.testing.assert_allclose(d.gamma_inv @ gamma_ref, np.eye(9), atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 5),
    m=st.integers(1, 2),
    points=st.lists(st.integers(1, 20), min_size=1, max_size=3, unique=True).map(sorted),
    spoints=st.lists(st.integers(1, 20), min_size=1, max_size=3, unique=True).map(sorted),
    dt=st.sampled_from([0.01, 0.1, 1.0]),
)
def test_beta_gamma_and_free_response_match_simulation(seed, n, m, points, spoints, dt):
    assume(m <= n)
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= rng.uniform(0.3, 1.05) / max(np.max(np.abs(np.linalg.eigvals(A))), 1e-9)
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(m, n))
    S = rng.normal(size=(m, n))
    model = DiscreteModel(A, B, C, dt)
    try:
        d = design_rpfc(model, points, 0.3, S, spoints, 0.5, "decay", warn_unstable=False)
    except DesignError:
        assume(False)
    beta_ref = predicted_by_simulation(C, A, B, points, dt)
    gamma_ref = predicted_by_simulation(S, A, B, spoints, dt)
    np.testing.assert_allclose(
        d.pfc.beta, beta_ref, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(beta_ref).max())
    )
    np.testing.assert_allclose(
        d.gamma, gamma_ref, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(gamma_ref).max())
    )
    # The free response rows [C A^i_j] applied to x0 equal the simulated unforced outputs.
    x0 = rng.normal(size=n)
    free_ref = free_by_simulation(C, A, x0, points)
    np.testing.assert_allclose(
        d.pfc.free_response @ x0, free_ref, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(free_ref).max())
    )
    # Whole prediction (eq. 16): any polynomial input from any x0 is C A^i x0 + beta mu.
    N = len(points)
    mu = rng.normal(size=N * m)
    x = x0.copy()
    outs = {}
    for j in range(max(points)):
        u = sum(mu[p * m : (p + 1) * m] * ((j * dt) ** p if p else 1.0) for p in range(N))
        x = A @ x + B @ u
        if j + 1 in points:
            outs[j + 1] = C @ x
    y_sim = np.concatenate([outs[i] for i in points])
    y_pred = d.pfc.free_response @ x0 + d.pfc.beta @ mu
    np.testing.assert_allclose(y_pred, y_sim, rtol=1e-8, atol=1e-11 * max(1.0, np.abs(y_sim).max()))


def test_response_lambda_closed_form():
    lam = response_lambda([80, 90, 150], 0.01, 0.2)
    np.testing.assert_allclose(
        lam, [1 - np.exp(-4.0), 1 - np.exp(-4.5), 1 - np.exp(-7.5)], rtol=1e-15
    )


def test_equal_points_rejected_not_silently_singular():
    with pytest.raises(DesignError, match="strictly increasing"):
        design_pfc(_double_integrator(), (80, 80, 150), 0.2)


@pytest.mark.parametrize("count", [1, 2, 3, 7, 8, 37])
@pytest.mark.parametrize("sequential", [100_000, 0], ids=["step-by-step", "doubling"])
def test_markov_parameters_match_matrix_powers(count, sequential, monkeypatch):
    """H[q] = M A^q B against numpy's matrix_power, for counts around powers of two, by
    both ways of computing them."""
    import rpfc.control.basis

    monkeypatch.setattr(rpfc.control.basis, "SEQUENTIAL_MARKOV", sequential)
    A = np.array([[0.9, 0.1, 0.0], [0.0, 0.8, 0.2], [0.1, 0.0, 0.7]])
    B = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    M = np.array([[1.0, 0.0, 2.0], [0.0, 1.0, 0.0]])
    H = markov_parameters(M, A, B, count)
    assert H.shape == (count, 2, 2)
    for q in range(count):
        np.testing.assert_allclose(H[q], M @ np.linalg.matrix_power(A, q) @ B, atol=1e-14)
