"""Closed-loop analysis (eqs. 50-53)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from rpfc import (
    PFC,
    RPFC,
    SIGMA_REFERENCES,
    DesignError,
    DiscreteModel,
    RPFCState,
    UnstableDesignWarning,
    closed_loop,
    design_pfc,
    design_rpfc,
    pfc_step,
    rpfc_step,
)
from strategies import rpfc_problems

I3, Z3 = np.eye(3), np.zeros((3, 3))
S_PAPER = np.hstack([I3, 10 * I3])


def paper_translational() -> DiscreteModel:
    A = np.block([[Z3, I3], [Z3, Z3]])
    return DiscreteModel.from_continuous(A, np.vstack([Z3, I3 / 0.5]), np.hstack([I3, Z3]), 0.01)


def paper_rotational() -> DiscreteModel:
    J = np.diag([0.008, 0.009, 0.015])
    A = np.block([[Z3, I3], [Z3, Z3]])
    return DiscreteModel.from_continuous(
        A, np.vstack([Z3, np.linalg.inv(J)]), np.hstack([I3, Z3]), 0.01
    )


TABLE2 = ((80, 90, 150), 0.2, (100, 110, 200), 0.5)
TABLE3 = ((15, 20, 100), 0.05, (15, 20, 100), 0.2)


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


def reference_closed_loop(model, points, T, S, spoints, Ts, reading):
    """Ae + Be Fe built from eqs. 50-51 (W form), from scratch."""
    A, B, C, dt = model.A, model.B, model.C, model.dt
    n, m = B.shape
    N, Ns = len(points), len(spoints)
    beta = basis_by_sums(C, A, B, points, dt)
    gamma = basis_by_sums(S, A, B, spoints, dt)
    lam = [1.0 - np.exp(-i * dt / T) for i in points]
    lam_s = np.array([1.0 - np.exp(-i * dt / Ts) for i in spoints])
    c = {"decay": -lam_s, "printed": -(1.0 + lam_s), "zero": -np.ones(Ns)}[reading]
    W_top = np.vstack(
        [
            np.hstack(
                [C @ ((1 - lam[j]) * np.eye(n) - np.linalg.matrix_power(A, i)), np.zeros((m, m))]
            )
            for j, i in enumerate(points)
        ]
    )
    W_bot = np.vstack([np.hstack([c[j] * S, -c[j] * np.eye(m)]) for j in range(Ns)])
    Iu = np.hstack([np.eye(m), np.zeros((m, (N - 1) * m))])
    Ius = np.hstack([np.eye(m), np.zeros((m, (Ns - 1) * m))])
    Fe = np.vstack([Iu @ np.linalg.solve(beta, W_top), Ius @ np.linalg.solve(gamma, W_bot)])
    Ae = np.block([[A, np.zeros((n, m))], [S @ (A - np.eye(n)), np.eye(m)]])
    Be = np.block([[B, B], [S @ B, np.zeros((m, m))]])
    return Ae, Be, Fe


# ------------------------------------------------------------ paper models


@pytest.mark.parametrize(
    ("name", "model_fn", "params"),
    [("translational", paper_translational, TABLE2), ("rotational", paper_rotational, TABLE3)],
)
def test_paper_loops_are_stable(name, model_fn, params):
    model = model_fn()
    points, T, spoints, Ts = params
    pfc = PFC(model, points, T)
    rep = closed_loop(pfc)
    rho_ref = np.max(np.abs(np.linalg.eigvals(model.A + model.B @ pfc.Kx)))
    print(f"\n{name} PFC: spectral radius {rep.spectral_radius:.6f}")
    assert rep.kind == "pfc"
    assert rep.stable
    assert rep.spectral_radius == pytest.approx(rho_ref, rel=1e-12)
    assert rep.spectral_radius < 1.0
    for reading in SIGMA_REFERENCES:
        c = RPFC(model, points, T, S_PAPER, spoints, Ts, reading)
        rep = closed_loop(c)
        Ae, Be, Fe = reference_closed_loop(model, points, T, S_PAPER, spoints, Ts, reading)
        rho_ref = np.max(np.abs(np.linalg.eigvals(Ae + Be @ Fe)))
        print(f"{name} RPFC ({reading}): spectral radius {rep.spectral_radius:.6f}")
        assert rep.kind == "rpfc"
        assert rep.stable
        assert rep.spectral_radius < 1.0
        assert rep.spectral_radius == pytest.approx(rho_ref, rel=1e-9)
        np.testing.assert_allclose(rep.Fe, Fe, rtol=1e-8, atol=1e-10 * np.abs(Fe).max())
        np.testing.assert_allclose(rep.Ae, Ae, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(rep.Be, Be, rtol=1e-14, atol=1e-15)


# ------------------------------------------------- closed loop vs simulation


@st.composite
def problems(draw):
    A, B, C, S, dt, points, T, spoints, Ts, reading, rng = draw(rpfc_problems())
    return DiscreteModel(A, B, C, dt), S, points, T, spoints, Ts, reading, rng


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(problems())
def test_closed_loop_matrix_reproduces_simulation(problem):
    model, S, points, T, spoints, Ts, reading, rng = problem
    A, B = model.A, model.B
    n, m = B.shape
    try:
        d = design_rpfc(model, points, T, S, spoints, Ts, reading, warn_unstable=False)
    except DesignError:
        assume(False)
    assume(d.pfc.beta_condition < 1e8 and d.gamma_condition < 1e8)
    steps = 8
    # PFC: x(k) = (A + B Kx)^k x0.
    rep_p = closed_loop(d.pfc)
    x0 = rng.normal(size=n)
    x = x0.copy()
    for k in range(1, steps + 1):
        u, _ = pfc_step(d.pfc, None, x, np.zeros(m))
        x = A @ x + B @ u
        ref = np.linalg.matrix_power(rep_p.matrix, k) @ x0
        np.testing.assert_allclose(x, ref, rtol=1e-7, atol=1e-9 * max(1.0, np.abs(ref).max()))
    # RPFC from an arbitrary [x0; z0] (z0 != S x0, so sigma(0) != 0).
    rep = closed_loop(d)
    assert rep.matrix.shape == (n + m, n + m)
    z0 = rng.normal(size=m)
    state = RPFCState(z=z0, u0=np.zeros(m), u1=np.zeros(m), sigma=np.zeros(m))
    x = x0.copy()
    xi0 = np.concatenate([x0, z0])
    # Both paths round differently, and a strongly non-normal loop (a large Ksigma) can
    # amplify the rounding with the transient growth of [x; z]; the comparison below is
    # meaningful where that growth stays moderate, so skip draws growing by > 1e3.
    growth = (
        max(np.abs(np.linalg.matrix_power(rep.matrix, k) @ xi0).max() for k in range(1, steps + 1))
        / np.abs(xi0).max()
    )
    assume(growth < 1e3)
    for k in range(1, steps + 1):
        u, state = rpfc_step(d, state, x, np.zeros(m))
        x = A @ x + B @ u
        ref = np.linalg.matrix_power(rep.matrix, k) @ xi0
        got = np.concatenate([x, state.z])
        np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-9 * max(1.0, np.abs(ref).max()))
    # Eq. 50-51 built independently give the same matrix.
    Ae, Be, Fe = reference_closed_loop(model, points, T, S, spoints, Ts, reading)
    ref_M = Ae + Be @ Fe
    np.testing.assert_allclose(
        rep.matrix, ref_M, rtol=1e-7, atol=1e-9 * max(1.0, np.abs(ref_M).max())
    )


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(problems())
def test_rpfc_spectrum_is_pfc_spectrum_plus_sigma_loop(problem):
    # In coordinates [x; sigma], sigma = S x - z, the loop is block triangular:
    # x+ = (A + B Kx) x + B Ks sigma,  sigma+ = (I + S B Ks) sigma.
    model, S, points, T, spoints, Ts, reading, _ = problem
    try:
        d = design_rpfc(model, points, T, S, spoints, Ts, reading, warn_unstable=False)
    except DesignError:
        assume(False)
    assume(d.pfc.beta_condition < 1e6 and d.gamma_condition < 1e6)
    n, m = model.n, model.m
    M = closed_loop(d).matrix
    Tr = np.block([[np.eye(n), np.zeros((n, m))], [S, -np.eye(m)]])  # [x; sigma] = Tr [x; z]
    Mt = Tr @ M @ np.linalg.inv(Tr)
    scale = max(1.0, np.abs(Mt).max())
    np.testing.assert_allclose(Mt[n:, :n], 0.0, atol=1e-9 * scale)
    np.testing.assert_allclose(Mt[:n, :n], model.A + model.B @ d.Kx, atol=1e-9 * scale)
    np.testing.assert_allclose(Mt[n:, n:], np.eye(m) + S @ model.B @ d.Ksigma, atol=1e-9 * scale)


# ------------------------------------------------------------ unstable case


def nmp_plant() -> DiscreteModel:
    # G(z) = 5/(z - 0.5) - 4/(z - 0.8) = (z - 2)/((z - 0.5)(z - 0.8)): a zero at z = 2.
    return DiscreteModel([[0.5, 0.0], [0.0, 0.8]], [[1.0], [1.0]], [[5.0, -4.0]], 0.1)


def test_nonminimum_phase_plant_with_first_point_one_is_unstable_and_warns():
    """With i1 = 1 the first row of beta is [C B, 0, 0], so u = (CB)^-1 [(1 - lambda1) C x
    - C A x + lambda1 yc]: then C (A + B Kx) = (1 - lambda1) C, and the other closed-loop
    pole is the plant zero z = 2 (the law inverts the plant). Both derived by hand."""
    model = nmp_plant()
    T = 0.3
    lam1 = 1.0 - np.exp(-model.dt / T)
    with pytest.warns(UnstableDesignWarning, match="unstable"):
        pfc = PFC(model, (1, 5, 10), T)
    rep = closed_loop(pfc)
    assert not rep.stable
    # Independent eigenvalues: the law built by hand from the first row alone.
    CB = (model.C @ model.B)[0, 0]
    Kx_hand = ((1 - lam1) * model.C - model.C @ model.A) / CB
    eig_hand = np.sort(np.linalg.eigvals(model.A + model.B @ Kx_hand).real)
    np.testing.assert_allclose(eig_hand, [1 - lam1, 2.0], rtol=1e-12)
    np.testing.assert_allclose(np.sort(rep.eigenvalues.real), eig_hand, rtol=1e-9)
    np.testing.assert_allclose(rep.eigenvalues.imag, 0.0, atol=1e-12)
    assert rep.spectral_radius == pytest.approx(2.0, rel=1e-9)
    assert "UNSTABLE" in str(rep)
    # RPFC contains the PFC loop (block-triangular), so it is unstable too.
    with pytest.warns(UnstableDesignWarning, match="RPFC closed loop"):
        r = RPFC(model, (1, 5, 10), T, [[1.0, 0.0]], (1, 2), 0.5, "decay")
    rep_r = closed_loop(r)
    assert not rep_r.stable
    assert rep_r.spectral_radius == pytest.approx(2.0, rel=1e-9)
    # With the warning disabled the design is still returned, and still unstable.
    assert not closed_loop(design_pfc(model, (1, 5, 10), T, warn_unstable=False)).stable


def test_open_loop_unstable_oscillator_with_a_far_point_is_unstable_and_warns():
    # A = 1.05 R(0.3): an unstable oscillatory plant (|eig| = 1.05). One far point h = 20.
    r, th, dt, h, T = 1.05, 0.3, 0.1, 20, 1.0
    A = r * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    B, C = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])
    np.testing.assert_allclose(np.abs(np.linalg.eigvals(A)), [r, r], rtol=1e-14)
    model = DiscreteModel(A, B, C, dt)
    with pytest.warns(UnstableDesignWarning, match="spectral radius"):
        pfc = PFC(model, (h,), T)
    rep = closed_loop(pfc)
    assert not rep.stable
    # Independent: the one-point law u = beta0^-1 [(1 - lambda) C - C A^h] x + ..., by hand.
    beta0 = sum(C @ np.linalg.matrix_power(A, j) @ B for j in range(h))
    lam = 1.0 - np.exp(-h * dt / T)
    Kx_hand = np.linalg.solve(beta0, (1 - lam) * C - C @ np.linalg.matrix_power(A, h))
    rho_hand = np.max(np.abs(np.linalg.eigvals(A + B @ Kx_hand)))
    assert rho_hand > 1.1
    assert rep.spectral_radius == pytest.approx(rho_hand, rel=1e-9)
    with pytest.warns(UnstableDesignWarning, match="RPFC closed loop"):
        rp = RPFC(model, (h,), T, [[1.0, 1.0]], (5,), 0.5, "zero")
    assert not closed_loop(rp).stable
    assert closed_loop(rp).spectral_radius >= rho_hand * (1 - 1e-9)


# ------------------------------------------------------------ report


def test_report_contents():
    model = paper_translational()
    rep = closed_loop(RPFC(model, TABLE2[0], TABLE2[1], S_PAPER, TABLE2[2], TABLE2[3], "zero"))
    mags = np.abs(rep.eigenvalues)
    assert np.all(np.diff(mags) <= 1e-15)  # decreasing magnitude
    assert rep.spectral_radius == mags[0]
    np.testing.assert_allclose(
        np.sort_complex(rep.eigenvalues), np.sort_complex(np.linalg.eigvals(rep.matrix)), atol=1e-12
    )
    np.testing.assert_allclose(np.exp(rep.continuous_poles * model.dt), rep.eigenvalues, atol=1e-12)
    assert rep.dt == 0.01
    text = str(rep)
    assert "RPFC closed loop: STABLE" in text
    assert f"{rep.spectral_radius:.6f}" in text
    d = rep.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["stable"] is True
    assert len(d["eigenvalues"]) == 9
    norms = rep.gain_norms()
    assert norms["Kx"] == pytest.approx(np.linalg.norm(rep.Kx, 2))
    assert set(norms) == {"Kx", "Kc", "Fe"}


def test_report_for_pfc_has_no_augmented_matrices():
    rep = closed_loop(design_pfc(paper_translational(), TABLE2[0], TABLE2[1]))
    assert rep.Fe is None
    assert rep.Ae is None
    assert rep.Be is None
    assert rep.matrix.shape == (6, 6)


def test_deadbeat_pole_at_zero_gives_infinite_continuous_pole():
    # x+ = u, y = x with one point and lambda -> the closed loop pole is exp(-dt/T).
    # A plant with A = 0, B = 1, C = 1: x+ = u, u = (1 - lambda) x + lambda yc, pole 1 - lambda.
    # A second state that is unobservable and unforced at 0 makes a pole exactly at 0.
    model = DiscreteModel([[0.0, 0.0], [0.0, 0.0]], [[1.0], [0.0]], [[1.0, 0.0]], 0.1)
    rep = closed_loop(PFC(model, (1,), 0.1))
    np.testing.assert_allclose(np.sort(np.abs(rep.eigenvalues)), [0.0, np.exp(-1.0)], atol=1e-15)
    assert np.isneginf(rep.continuous_poles[-1].real)
    assert rep.continuous_poles[0].real == pytest.approx(-10.0, rel=1e-12)
    json.dumps(rep.to_dict(), allow_nan=False)
    assert "-inf" in str(rep)


def test_closed_loop_rejects_other_objects():
    with pytest.raises(DesignError, match="closed_loop needs"):
        closed_loop(object())  # type: ignore[arg-type]
