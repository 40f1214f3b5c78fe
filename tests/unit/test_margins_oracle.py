"""Margins against an independent oracle: scale the loop and watch its eigenvalues.

For a loop ``L(z) = C (zI - A)^-1 B`` closed as ``s+ = (A - k B C) s``, the upper gain
margin is the first real gain ``k > 1`` where an eigenvalue reaches the unit circle, the
phase margin the first rotation ``e^{j theta}`` that does, and an integer extra delay of
``d`` samples below the delay margin keeps the loop stable. None of this uses the
frequency response the margins are computed from.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize
import scipy.signal
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rpfc import PFC, RPFC, DiscreteModel
from rpfc.analysis import robustness
from rpfc.analysis.margins import DELAY_SCAN_LIMIT, default_omega, siso_margins
from rpfc.analysis.transfer import LoopTransfer


def _rho(A, B, C, f):
    return float(np.max(np.abs(np.linalg.eigvals(A - f * (B @ C)))))


def _rhos(A, B, C, fs):
    """``_rho`` at every factor of ``fs`` (one batched eigenvalue call)."""
    M = A[None] - np.asarray(fs)[:, None, None] * (B @ C)[None]
    return np.max(np.abs(np.linalg.eigvals(M)), axis=1)


def _first_boundary(fun, many, lo, hi, points=1500, geometric=True):
    """The first x in (lo, hi] (scanning from lo) where fun(x) >= 0, refined by Brent
    (``many`` is ``fun`` at an array of x: the scan in one batched call)."""
    xs = np.geomspace(lo, hi, points) if geometric else np.linspace(lo, hi, points)
    hits = np.flatnonzero(many(xs[1:]) >= 0.0)
    if hits.size == 0:
        return None
    prev, x = xs[hits[0]], xs[hits[0] + 1]
    return float(scipy.optimize.brentq(fun, prev, x, xtol=1e-15, rtol=1e-14))


def oracle_upper_gain(L):
    return _first_boundary(
        lambda k: _rho(L.A, L.B, L.C, k) - 1.0, lambda k: _rhos(L.A, L.B, L.C, k) - 1.0, 1.0, 1e6
    )


def oracle_lower_gain(L):
    return _first_boundary(
        lambda k: _rho(L.A, L.B, L.C, 1.0 / k) - 1.0,
        lambda k: _rhos(L.A, L.B, L.C, 1.0 / k) - 1.0,
        1.0,
        1e6,
    )


def oracle_phase(L):
    """Smallest |theta| (deg) at which rotating the loop by e^{-j theta} makes it marginal."""
    best = None
    for sign in (1.0, -1.0):
        th = _first_boundary(
            lambda t, s=sign: _rho(L.A, L.B, L.C, np.exp(-1j * s * t)) - 1.0,
            lambda t, s=sign: _rhos(L.A, L.B, L.C, np.exp(-1j * s * t)) - 1.0,
            0.0,
            np.pi,
            points=2000,
            geometric=False,
        )
        if th is not None and (best is None or th < best):
            best = th
    return None if best is None else float(np.degrees(best))


def delayed_stable(L, d):
    """Is the loop stable with d extra samples of delay at the plant input?"""
    n = L.A.shape[0]
    if d == 0:
        return _rho(L.A, L.B, L.C, 1.0) < 1.0
    N = n + d
    M = np.zeros((N, N))
    M[:n, :n] = L.A
    M[:n, n + d - 1 : n + d] = L.B  # v(k) = q_d(k)
    M[n : n + 1, :n] = -L.C  # q_1(k+1) = u(k) = -C s(k)
    for j in range(1, d):
        M[n + j, n + j - 1] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(M)))) < 1.0


@st.composite
def stable_loops(draw):
    n = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    A = rng.normal(0.0, 0.7, (n, n))
    B = rng.normal(0.0, 1.0, (n, 1))
    radii = rng.uniform(0.05, 0.95, n)
    poles = radii * np.sign(rng.normal(size=n))  # real, distinct: place_poles accepts them
    poles = np.sort(poles + np.arange(n) * 1e-3)
    try:
        K = scipy.signal.place_poles(A, B, poles).gain_matrix
    except ValueError:
        K = np.zeros((1, n))
    C = K  # closed loop A - B C
    if _rho(A, B, C, 1.0) >= 0.999 or not np.all(np.isfinite(C)) or np.max(np.abs(C)) > 1e3:
        C = 0.3 * rng.normal(size=(1, n))
    dt = float(draw(st.sampled_from([0.001, 0.01, 0.1, 1.0])))
    return LoopTransfer(A, B, C, dt)


def _check(L, m):
    up = oracle_upper_gain(L)
    if up is None:
        assert m.upper_gain_margin == np.inf
    else:
        assert m.upper_gain_margin_db == pytest.approx(20 * np.log10(up), abs=1e-6)
    low = oracle_lower_gain(L)
    if low is None:
        assert m.lower_gain_margin == 0.0
    else:
        assert m.lower_gain_margin_db == pytest.approx(-20 * np.log10(low), abs=1e-6)
    pm = oracle_phase(L)
    if pm is None:
        assert m.phase_margin == np.inf
    else:
        assert abs(m.phase_margin) == pytest.approx(pm, abs=1e-6)
    # whole samples of delay: rpfc's count against the explicit delayed loop built here
    tol = m.delay_samples_tolerated
    assert all(delayed_stable(L, d) for d in range(tol + 1))
    if tol < DELAY_SCAN_LIMIT and tol < np.ceil(m.delay_margin_samples):
        assert not delayed_stable(L, tol + 1)
    Lm1 = (L.C @ np.linalg.solve(-np.eye(L.A.shape[0]) - L.A, L.B))[0, 0]
    if np.isfinite(m.delay_margin_samples) and abs(Lm1) < 1.0:
        # the fractional delay margin bounds the whole samples (z = -1 inside the circle)
        assert tol >= min(int(np.floor(m.delay_margin_samples - 1e-9)), DELAY_SCAN_LIMIT)
    # the stability margin is the distance to -1, no larger than any sample of it
    z = np.exp(1j * np.linspace(1e-7, np.pi, 20001))  # z = 1 may be a pole
    n = L.A.shape[0]
    Lz = (L.C @ np.linalg.solve(z[:, None, None] * np.eye(n) - L.A, L.B))[:, 0, 0]  # batched
    assert m.stability_margin <= float(np.min(np.abs(1 + Lz))) + 1e-12
    assert m.stability_margin >= float(np.min(np.abs(1 + Lz))) - 1e-3


def _random_case(L):
    if _rho(L.A, L.B, L.C, 1.0) >= 1.0 - 1e-3:
        return  # not a stable loop: the margins mean nothing
    _check(L, siso_margins(L, default_omega(L.dt)))


# 3 random loops in the quick run: the property is checked on 300 in the integration run
@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stable_loops())
def test_margins_equal_the_eigenvalue_scan_on_random_stable_loops(L):
    _random_case(L)


@pytest.mark.integration  # 300 random loops (~1 min)
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stable_loops())
def test_margins_equal_the_eigenvalue_scan_on_many_random_stable_loops(L):
    _random_case(L)


def _dc_motor():
    return DiscreteModel.from_continuous([[-10.01]], [[1.0]], [[1.0]], 0.01)


def test_dc_motor_rpfc_gain_margin_is_at_z_minus_1():
    """The crossing python-control misses: L(-1) < 0, so the loop scaled by 1 / |L(-1)|
    has an eigenvalue on z = -1."""
    c = RPFC(_dc_motor(), time_constant=0.1, coincidence_times=[0.1], switching_matrix=[[1.0]],
             sigma_time_constant=0.05, sigma_coincidence_times=[0.05])  # fmt: skip
    rep = robustness(c)
    ch = rep.channels[0]
    L = rep.loop
    Lm1 = (L.C @ np.linalg.solve(-np.eye(L.A.shape[0]) - L.A, L.B))[0, 0]
    assert Lm1 < 0
    assert ch.phase_crossover == np.pi / L.dt
    assert ch.gain_margin == pytest.approx(1 / abs(Lm1), rel=1e-12)
    eig = np.linalg.eigvals(L.A - ch.gain_margin * L.B @ L.C)
    assert np.min(np.abs(eig + 1.0)) < 1e-9
    _check(L.channel(0), ch)


@pytest.mark.parametrize(
    "controller",
    [
        lambda: PFC(_dc_motor(), time_constant=0.1, coincidence_times=[0.1]),
        lambda: PFC(
            DiscreteModel.from_continuous([[0, 1], [400, 0]], [[0], [10]], [[1, 0]], 0.005),
            (10, 20, 40),
            0.05,
        ),
        lambda: RPFC(
            DiscreteModel.from_continuous([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0.01),
            (80, 90, 150),
            0.2,
            [[1.0, 10.0]],
            (100, 110, 200),
            0.5,
        ),
    ],
    ids=["dc-motor-pfc", "maglev-pfc", "double-integrator-rpfc"],
)
def test_design_loops_against_the_oracle(controller):
    rep = robustness(controller())
    assert rep.verdict == "STABLE"
    _check(rep.loop.channel(0), rep.channels[0])


def test_unstable_loop_prints_no_margins():
    m = DiscreteModel.from_continuous([[0, 1], [400, 0]], [[0], [10]], [[1, 0]], 0.005)
    c = PFC(m, (10, 20, 40), 0.05)
    bad = DiscreteModel(m.A * 1.2, m.B, m.C, m.dt)  # a true plant the loop cannot hold
    rep = robustness(c, bad)
    assert rep.verdict == "UNSTABLE"
    assert rep.spectral_radius > 1.0
    text = str(rep)
    assert "no margins" in text
    assert "UNSTABLE" in text
    assert "Ms =" not in text
    d = rep.to_dict()
    assert d["margins_meaningful"] is False
    assert d["disk_margin"] is None
    assert all(v is None for ch in d["channels"] for v in ch.values())
