"""Switching-surface design: pole placement and LQ of the sliding dynamics."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from rpfc import (
    RPFC,
    DesignError,
    DiscreteModel,
    closed_loop,
    paper_switching_matrix,
    sliding_dynamics,
    switching_matrix_lq,
    switching_matrix_place,
)


def double_integrator(dt=0.01):
    return DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], dt)


def equivalent_control_eigs(model, S):
    """Eigenvalues of A - B (S B)^-1 S A: the sliding poles plus m zeros (B is in its kernel)."""
    Aeq = model.A - model.B @ np.linalg.solve(S @ model.B, S @ model.A)
    return np.linalg.eigvals(Aeq)


def tustin_sliding_pole(a, dt):
    """Sliding pole of the ZOH double integrator on y_dot = -a y, derived by hand.

    On the surface: y+ = y + dt ydot + dt^2/2 u, ydot+ = ydot + dt u, ydot = -a y,
    ydot+ = -a y+. Eliminating u gives y+ = y (2 - a dt) / (2 + a dt).
    """
    return (2.0 - a * dt) / (2.0 + a * dt)


# ------------------------------------------------------------ pole placement


@pytest.mark.parametrize("s_cont", [-0.1, -1.0, -5.0, -20.0])
def test_place_double_integrator_against_hand_derivation(s_cont):
    dt = 0.01
    model = double_integrator(dt)
    a = -s_cont
    p = tustin_sliding_pole(a, dt)
    S = switching_matrix_place(model, [p])
    assert S.shape == (1, 2)
    # The surface s1 y + s2 ydot = 0 must be ydot = -a y: s1 / s2 = a.
    assert S[0, 0] / S[0, 1] == pytest.approx(a, rel=1e-10)
    np.testing.assert_allclose(np.linalg.eigvals(sliding_dynamics(model, S)), [p], rtol=1e-12)
    # Continuous pole of the surface is -s1/s2; the discrete pole approximates exp(-a dt):
    # log(p)/dt = -(2/dt) atanh(a dt/2) = -a - a^3 dt^2/12 - ..., so the gap is O(a^3 dt^2).
    s_equiv = np.log(p) / dt
    assert abs(s_equiv - (-S[0, 0] / S[0, 1])) <= 1.01 * a**3 * dt**2 / 12 + 1e-12


def test_paper_S_sliding_pole_double_integrator():
    dt = 0.01
    model = double_integrator(dt)
    # S = [1, 10]: y + 10 ydot = 0, continuous pole -0.1.
    lam = np.linalg.eigvals(sliding_dynamics(model, [[1.0, 10.0]]))
    np.testing.assert_allclose(lam, [tustin_sliding_pole(0.1, dt)], rtol=1e-13)
    eigs = np.sort(np.abs(equivalent_control_eigs(model, np.array([[1.0, 10.0]]))))
    np.testing.assert_allclose(eigs, [0.0, tustin_sliding_pole(0.1, dt)], atol=1e-12)


@st.composite
def models_and_poles(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(2, 5))
    m = draw(st.integers(1, 2))
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(m, n))
    k = n - m
    # Distinct real poles (repeated poles are not placeable with a single input).
    poles = np.sort(rng.uniform(-0.9, 0.9, size=k))
    return DiscreteModel(A, B, C, 0.1), poles


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(models_and_poles())
def test_place_random_models(problem):
    model, poles = problem
    assume(len(poles) < 2 or np.min(np.diff(poles)) > 0.05)
    try:
        S = switching_matrix_place(model, poles)
    except DesignError:
        assume(False)
    assert S.shape == (model.m, model.n)
    got = np.sort(np.linalg.eigvals(sliding_dynamics(model, S)).real)
    np.testing.assert_allclose(got, poles, atol=1e-7)
    # Independent: equivalent-control closed loop has those poles plus m zeros.
    eq = np.linalg.eigvals(equivalent_control_eigs_matrix(model, S))
    expected = np.sort(np.concatenate([poles, np.zeros(model.m)]))
    np.testing.assert_allclose(np.sort(eq.real), expected, atol=1e-6)
    np.testing.assert_allclose(eq.imag, 0.0, atol=1e-6)


def equivalent_control_eigs_matrix(model, S):
    return model.A - model.B @ np.linalg.solve(S @ model.B, S @ model.A)


def test_place_complex_pair():
    rng = np.random.default_rng(5)
    model = DiscreteModel(
        rng.normal(size=(4, 4)), rng.normal(size=(4, 1)), rng.normal(size=(1, 4)), 0.1
    )
    poles = np.array([0.5 + 0.3j, 0.5 - 0.3j, -0.2])
    S = switching_matrix_place(model, poles)
    got = np.linalg.eigvals(sliding_dynamics(model, S))
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(poles), atol=1e-8)


def test_place_rejects_bad_poles():
    model = double_integrator()
    with pytest.raises(DesignError, match="n - m = 1"):
        switching_matrix_place(model, [0.5, 0.6])
    with pytest.raises(DesignError, match="inside the unit circle"):
        switching_matrix_place(model, [1.2])


# ------------------------------------------------------------ LQ


def test_lq_scalar_reduced_problem_closed_form_and_scipy():
    dt = 0.05
    model = double_integrator(dt)
    Q = np.array([[2.0, 0.3], [0.3, 0.5]])
    S = switching_matrix_lq(model, Q)
    # Regular form built by hand: b spans range(B), bp is orthogonal to it.
    b = model.B[:, 0] / np.linalg.norm(model.B[:, 0])
    bp = np.array([-b[1], b[0]])
    a = bp @ model.A @ bp  # A11
    c = bp @ model.A @ b  # A12
    q, s, r = bp @ Q @ bp, bp @ Q @ b, b @ Q @ b  # Q11, Q12, Q22
    # Scalar DARE with cross term, multiplied out:
    # c^2 P^2 - (r (a^2 - 1) + q c^2 - 2 a c s) P - (q r - s^2) = 0; stabilising root > 0.
    coeffs = [c**2, -(r * (a**2 - 1) + q * c**2 - 2 * a * c * s), -(q * r - s**2)]
    p_hand = max(np.roots(coeffs).real)
    assert p_hand > 0
    p_scipy = scipy.linalg.solve_discrete_are(
        np.array([[a]]), np.array([[c]]), np.array([[q]]), np.array([[r]]), s=np.array([[s]])
    )[0, 0]
    assert p_hand == pytest.approx(p_scipy, rel=1e-9)
    K = (a * c * p_hand + s) / (r + c**2 * p_hand)
    S_ref = K * bp + b  # x2 = -K x1  <=>  [K, 1] [x1; x2] = 0
    # S is defined up to a scalar factor: normalise both so that S b = 1.
    np.testing.assert_allclose(S[0] / (S[0] @ b), S_ref, rtol=1e-9, atol=1e-12)
    pole = a - c * K
    assert abs(pole) < 1
    np.testing.assert_allclose(np.linalg.eigvals(sliding_dynamics(model, S)), [pole], rtol=1e-9)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(0, 2**32 - 1), st.integers(2, 5), st.integers(1, 2))
def test_lq_random_models_stable_and_match_independent_dare(seed, n, m):
    rng = np.random.default_rng(seed)
    model = DiscreteModel(
        rng.normal(size=(n, n)), rng.normal(size=(n, m)), rng.normal(size=(m, n)), 0.1
    )
    G = rng.normal(size=(n, n))
    Q = G @ G.T + 0.5 * np.eye(n)
    try:
        S = switching_matrix_lq(model, Q)
    except DesignError:
        assume(False)
    assert np.all(np.abs(np.linalg.eigvals(sliding_dynamics(model, S))) < 1.0)
    k = n - m
    if k == 0:
        # No sliding dynamics: any invertible S; (S B)^-1 S = B^-1.
        np.testing.assert_allclose(
            np.linalg.solve(S @ model.B, S), np.linalg.inv(model.B), atol=1e-8
        )
        return
    # Independent regular form from scipy's orth/null_space (different bases than QR):
    # the optimal surface is basis independent, so (S B)^-1 S must agree.
    U1 = scipy.linalg.null_space(model.B.T)  # complement of range(B), (n, n-m)
    U2 = scipy.linalg.orth(model.B)  # range(B), (n, m)
    Tm = np.vstack([U1.T, U2.T])
    Ar = Tm @ model.A @ Tm.T
    Qr = Tm @ Q @ Tm.T
    A11, A12 = Ar[:k, :k], Ar[:k, k:]
    Q11, Q12, Q22 = Qr[:k, :k], Qr[:k, k:], Qr[k:, k:]
    try:
        P = scipy.linalg.solve_discrete_are(A11, A12, Q11, Q22, s=Q12)
    except (np.linalg.LinAlgError, ValueError):
        assume(False)
    K = np.linalg.solve(Q22 + A12.T @ P @ A12, A12.T @ P @ A11 + Q12.T)
    S_ref = np.hstack([K, np.eye(m)]) @ Tm
    norm = np.linalg.solve(S @ model.B, S)
    norm_ref = np.linalg.solve(S_ref @ model.B, S_ref)
    np.testing.assert_allclose(
        norm, norm_ref, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(norm_ref).max())
    )


def test_lq_rejects_bad_Q():
    model = double_integrator()
    with pytest.raises(DesignError, match="symmetric"):
        switching_matrix_lq(model, [[1.0, 2.0], [0.0, 1.0]])
    with pytest.raises(DesignError, match="positive definite"):
        switching_matrix_lq(model, [[1.0, 0.0], [0.0, -1.0]])


# ------------------------------------------------------------ paper S


def test_paper_switching_matrix_is_accepted_directly_by_rpfc():
    I3, Z3 = np.eye(3), np.zeros((3, 3))
    S = paper_switching_matrix(3)
    np.testing.assert_array_equal(S, np.hstack([I3, 10 * I3]))
    model = DiscreteModel.from_continuous(
        np.block([[Z3, I3], [Z3, Z3]]), np.vstack([Z3, 2 * I3]), np.hstack([I3, Z3]), 0.01
    )
    for S_in in (S, S.tolist(), np.hstack([I3, 10 * I3])):
        c = RPFC(model, (80, 90, 150), 0.2, S_in, (100, 110, 200), 0.5, "zero")
        np.testing.assert_array_equal(c.design.switching_matrix, S)
        assert closed_loop(c).stable
    # Each axis of the paper surface is a double-integrator surface with pole -0.1 (Tustin).
    lam = np.sort(np.linalg.eigvals(sliding_dynamics(model, S)).real)
    np.testing.assert_allclose(lam, [tustin_sliding_pole(0.1, 0.01)] * 3, rtol=1e-12)


def test_designed_surfaces_work_in_rpfc():
    model = double_integrator(0.01)
    S_place = switching_matrix_place(model, [tustin_sliding_pole(2.0, 0.01)])
    S_lq = switching_matrix_lq(model)
    for S in (S_place, S_lq):
        c = RPFC(model, (80, 90, 150), 0.2, S, (100, 110, 200), 0.5)
        assert closed_loop(c).stable


def test_sliding_dynamics_rejects_bad_S():
    model = double_integrator()
    with pytest.raises(DesignError, match=r"shape \(1, 2\)"):
        sliding_dynamics(model, [[1.0, 2.0, 3.0]])
    sing = DiscreteModel([[1.0, 1.0], [0.0, 1.0]], [[0.0], [1.0]], [[1.0, 0.0]], 1.0)
    with pytest.raises(DesignError, match="S B is singular"):
        sliding_dynamics(sing, [[1.0, 0.0]])
